#include "server/api/codecs_ism.hpp"

#include "codec/field_table.hpp"

#include <cmath>

#include "engine/common/error.hpp"
#include "engine/topology/topology.hpp"
#include "server/api/codecs.hpp"

namespace asr::server {

namespace {

constexpr EnumNames<ism::ReferenceRule, 2> kReferenceRuleNames{{{
    {ism::ReferenceRule::StableOrientation, "stable_orientation"},
    {ism::ReferenceRule::Original, "original"},
}}};

}  // namespace

namespace {

// The heuristic trainer's parameters, each field once (codec/field_table.hpp).
const json_fields::FieldTable<ism::TrainerParameters>& trainer_fields() {
  static const auto table =
      json_fields::FieldTable<ism::TrainerParameters>()
          .boolean(
              "use_clustering", [](auto& p) -> auto& { return p.use_clustering; })
          .number(
              "static_break_ratio", [](auto& p) -> auto& { return p.static_break_ratio; })
          .number(
              "together_ratio", [](auto& p) -> auto& { return p.together_ratio; })
          .number(
              "max_angle_deviation_deg", [](auto& p) -> auto& { return p.max_angle_deviation_deg; })
          .number(
              "cluster_confidence_min", [](auto& p) -> auto& { return p.cluster_confidence_min; })
          .integer(
              "skips", [](auto& p) -> auto& { return p.skips; }, 0, 100000)
          .text(
              "reference_type", [](auto& p) -> auto& { return p.reference_type; }, 200)
          .choice(
              "reference_rule", [](auto& p) -> auto& { return p.reference_rule; },
              kReferenceRuleNames)
          .number(
              "stable_orientation_deg", [](auto& p) -> auto& { return p.stable_orientation_deg; })
          .boolean(
              "orientation_breaks", [](auto& p) -> auto& { return p.orientation_breaks; })
          .boolean(
              "unfold_flips", [](auto& p) -> auto& { return p.unfold_flips; });
  return table;
}

}  // namespace

ism::TrainerParameters read_trainer_parameters(const json& body) {
  ism::TrainerParameters p;
  trainer_fields().read(body, "", p);
  p.validate();
  return p;
}

json write_trainer_parameters(const ism::TrainerParameters& p) {
  return trainer_fields().write(p);
}

json write_track_reports(const std::vector<ism::TrackReport>& report) {
  json out = json::array();
  for (const auto& r : report) {
    out.push_back(
        {{"type", r.key.type},
         {"id", r.key.instance_id},
         {"orientation_spread_deg",
          std::isfinite(r.orientation_spread_deg) ? json(r.orientation_spread_deg) : json(nullptr)},
         {"flips", r.flips},
         {"unfolded", r.unfolded},
         {"rotation_invariant", r.rotation_invariant}});
  }
  return out;
}

Trainer read_trainer(const json& body) {
  const auto* v = optional_field(body, "trainer");
  if (!v) return Trainer::Heuristic;
  const std::string name = as_string(*v, "/trainer", 40);
  const auto t = kTrainerNames.parse(name);
  if (!t) throw InvalidArgument("/trainer", "must be " + kTrainerNames.choices());
  return *t;
}

double read_learning_deadline(const json& body) {
  const auto* v = optional_field(body, "deadline_s");
  if (!v) return kDefaultLearningDeadlineS;
  const double d = as_number(*v, "/deadline_s");
  if (!(d >= 1.0 && d <= kMaxLearningDeadlineS))
    throw InvalidArgument("/deadline_s", "must be in 1…86400 seconds");
  return d;
}

namespace {

// The combinatorial trainer's parameters but the seed (one value for the search and the cost),
// each field once.
const json_fields::FieldTable<topology::CombinatorialParameters>& combinatorial_fields() {
  using P = topology::CombinatorialParameters;
  static const auto table =
      json_fields::FieldTable<P>()
          .also("trainer")
          .also("seed")
          .also("deadline_s")
          .choice(
              "search", [](auto& p) -> auto& { return p.search.search; }, topology::kSearchNames)
          .choice(
              "start", [](auto& p) -> auto& { return p.search.start; }, topology::kStartNames)
          .integer(
              "skips", [](auto& p) -> auto& { return p.tracks.skips; }, 0, 100000)
          .number(
              "alpha", [](auto& p) -> auto& { return p.cost.alpha; })
          .number(
              "beta", [](auto& p) -> auto& { return p.cost.beta; })
          .number(
              "gamma", [](auto& p) -> auto& { return p.cost.gamma; })
          .integer(
              "test_sets", [](auto& p) -> auto& { return p.cost.test_sets; }, 0, 1000000)
          .number(
              "accept", [](auto& p) -> auto& { return p.cost.accept; })
          .integer(
              "held_out", [](auto& p) -> auto& { return p.cost.held_out; }, 0, 1000000)
          .integer(
              "evaluation_snapshots", [](auto& p) -> auto& { return p.cost.evaluation_snapshots; },
              0, 1000000)
          .integer(
              "predictions", [](auto& p) -> auto& { return p.cost.predictions; }, 0, 1000000)
          .integer(
              "max_levels", [](auto& p) -> auto& { return p.cost.max_levels; }, 0, 1000)
          .integer(
              "max_neighbours", [](auto& p) -> auto& { return p.search.max_neighbours; }, 0,
              1000000)
          .integer(
              "restarts", [](auto& p) -> auto& { return p.search.restarts; }, 0, 1000000)
          .number(
              "record_delta", [](auto& p) -> auto& { return p.search.record_delta; })
          .number(
              "temperature", [](auto& p) -> auto& { return p.search.temperature; })
          .number(
              "cooling", [](auto& p) -> auto& { return p.search.cooling; })
          .integer(
              "cooling_every", [](auto& p) -> auto& { return p.search.cooling_every; }, 0, 1000000)
          .number(
              "min_temperature", [](auto& p) -> auto& { return p.search.min_temperature; })
          .integer(
              "max_evaluations", [](auto& p) -> auto& { return p.search.max_evaluations; }, 0,
              10000000);
  return table;
}

}  // namespace

topology::CombinatorialParameters read_combinatorial_parameters(const json& body) {
  topology::CombinatorialParameters p;
  combinatorial_fields().read(body, "", p);
  if (const auto* v = optional_field(body, "seed")) {
    const auto seed = static_cast<std::uint64_t>(as_integer(*v, "/seed", 0, (1ll << 53)));
    p.search.seed = seed;
    p.cost.seed = seed;
  }
  if (p.search.start == topology::Start::Given)
    throw InvalidArgument("/start", "must be random or best_star over HTTP");
  p.validate();
  return p;
}

json write_combinatorial_parameters(const topology::CombinatorialParameters& p) {
  json out = combinatorial_fields().write(p);
  out["trainer"] = "combinatorial";
  out["seed"] = p.search.seed;
  return out;
}

namespace {

json write_terms(const topology::CostTerms& t) {
  return {{"false_positives", t.false_positives},
          {"work", t.work},
          {"prediction_error_m", t.prediction_m},
          {"cost", t.feasible() ? json(t.cost) : json(nullptr)}};
}

json write_pairs(const std::vector<std::pair<ism::MemberKey, ism::MemberKey>>& pairs) {
  json out = json::array();
  for (const auto& [a, b] : pairs)
    out.push_back(
        {{{"type", a.type}, {"id", a.instance_id}}, {{"type", b.type}, {"id", b.instance_id}}});
  return out;
}

}  // namespace

json write_combinatorial_outcome(const topology::CombinatorialResult& r) {
  const auto& b = r.bounds;
  return {{"terms", write_terms(r.terms)},
          {"bounds",
           {{"false_positives", {b.fp_min, b.fp_max}},
            {"work", {b.work_min, b.work_max}},
            {"prediction_error_m", {b.prediction_min, b.prediction_max}}}},
          {"relations", write_pairs(r.relations)},
          {"topologies_evaluated", r.evaluated},
          {"steps", r.steps},
          {"levels", r.levels}};
}

json write_relations(const ism::IsmTree& tree) {
  return write_pairs(topology::modelled_relations(tree));
}

json write_model_summary(const std::string& category, const storage::ModelRecord& rec) {
  const auto& t = rec.tree;
  json isms = json::array();
  for (const auto& [name, m] : t.isms) {
    json members = json::array();
    std::size_t votes = 0;
    for (const auto& [key, v] : m.votes) {
      members.push_back({{"type", key.type},
                         {"id", key.instance_id},
                         {"virtual", t.is_virtual(key)},
                         {"vote_count", v.size()}});
      votes += v.size();
    }
    json ref = nullptr;
    if (m.reference) ref = {{"type", m.reference->type}, {"id", m.reference->instance_id}};
    isms.push_back({{"name", name},
                    {"expected_max_weight", m.expected_max_weight},
                    {"height", t.height(name)},
                    {"reference", ref},
                    {"members", std::move(members)},
                    {"vote_count", votes}});
  }
  json objects = json::array();
  for (const auto& [key, n] : t.leaf_occurrences()) {
    objects.push_back({{"type", key.type}, {"id", key.instance_id}, {"occurrences", n}});
  }
  json params = nullptr;
  if (!rec.parameters.empty()) params = json::parse(rec.parameters, nullptr, false);
  if (params.is_discarded()) params = nullptr;
  json optimisation = nullptr;  // stored with the parameters, shown beside them
  if (params.is_object() && params.contains("outcome")) {
    optimisation = params["outcome"];
    params.erase("outcome");
  }
  json trainer = nullptr;  // imported trees say nothing of how they were learnt
  if (rec.source == "learned")
    trainer =
        params.is_object() && params.contains("trainer") ? params["trainer"] : json("heuristic");
  json relations = write_relations(t);
  const std::size_t relation_count = relations.size();
  return {{"category", category},
          {"source", rec.source},
          {"trainer", trainer},
          {"created_at", rec.created_at},
          {"parameters", params},
          {"optimisation", optimisation},
          {"relations", std::move(relations)},
          {"relation_count", relation_count},
          {"root", t.root},
          {"height", t.height()},
          {"ism_count", t.isms.size()},
          {"vote_count", t.vote_count()},
          {"objects", std::move(objects)},
          {"isms", std::move(isms)}};
}

ism::RecognitionParameters read_recognition_parameters(const json& body) {
  ism::RecognitionParameters p;
  if (const auto* v = optional_field(body, "rater")) p.rater = as_enum(*v, "/rater", kRaterNames);
  if (const auto* v = optional_field(body, "bin_size")) p.bin_size_m = as_number(*v, "/bin_size");
  if (const auto* v = optional_field(body, "max_projection_angle_deg")) {
    p.max_projection_angle_deg = as_number(*v, "/max_projection_angle_deg");
  }
  if (const auto* v = optional_field(body, "max_results_per_category")) {
    p.max_results_per_category =
        static_cast<int>(as_integer(*v, "/max_results_per_category", 0, kMaxAnswerInstances));
  }
  if (const auto* v = optional_field(body, "min_confidence"))
    p.min_confidence = as_number(*v, "/min_confidence");
  p.validate();
  return p;
}

json write_instance(const ism::SceneInstance& inst) {
  json objects = json::array();
  for (const auto& o : inst.objects) {
    objects.push_back({{"type", o.type},
                       {"id", o.instance_id},
                       {"pose", write_pose(o.pose)},
                       {"score", finite_or_null(o.score)}});
  }
  json missing = json::array();
  for (const auto& k : inst.missing) missing.push_back({{"type", k.type}, {"id", k.instance_id}});
  json subs = json::array();
  for (const auto& s : inst.sub_instances) subs.push_back(write_instance(s));
  return {{"id", inst.id},
          {"category", inst.category},
          {"confidence", finite_or_null(inst.confidence)},
          {"complete", inst.complete},
          {"reference_pose", write_pose(inst.reference_pose)},
          {"objects", std::move(objects)},
          {"missing", std::move(missing)},
          {"sub_instances", std::move(subs)}};
}

json write_prediction(const prediction::PosePrediction& p) {
  json los = json::array();
  for (const auto& l : p.lines_of_sight)
    los.push_back({{"direction", write_vec3(l.direction)}, {"active", l.active}});
  return {{"type", p.type},
          {"id", p.instance_id},
          {"pose", write_pose(p.pose)},
          {"category", p.category},
          {"instance_id", p.source_instance},
          {"path_length", p.path_length},
          {"lines_of_sight", std::move(los)}};
}

ReadPrediction read_prediction(const json& v, const std::string& p) {
  reject_unknown_fields(
      v, {"type", "id", "pose", "category", "instance_id", "path_length", "lines_of_sight"}, p);
  ReadPrediction r;
  nbv::NbvPrediction& pr = r.prediction;
  pr.type = as_string(require_field(v, "type", p), p + "/type", 200);
  if (pr.type.empty()) throw InvalidArgument(p + "/type", "must not be empty");
  if (const auto* id = optional_field(v, "id")) pr.instance_id = as_string(*id, p + "/id", 200);
  const geometry::Pose pose = read_pose(require_field(v, "pose", p), p + "/pose");
  pr.position = pose.position;
  r.orientation = pose.orientation;
  const auto* los = optional_field(v, "lines_of_sight");
  if (!los) return r;
  r.has_lines = true;
  const auto& l = as_array(*los, p + "/lines_of_sight", 10000);
  for (std::size_t k = 0; k < l.size(); ++k) {
    const std::string lp = pointer_append(p + "/lines_of_sight", k);
    reject_unknown_fields(l[k], {"direction", "active"}, lp);
    pr.lines.push_back(read_direction(require_field(l[k], "direction", lp), lp + "/direction"));
    bool active = true;
    if (const auto* a = optional_field(l[k], "active")) active = as_bool(*a, lp + "/active");
    pr.active.push_back(active ? 1 : 0);
  }
  return r;
}

}  // namespace asr::server
