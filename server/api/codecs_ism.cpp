#include "server/api/codecs_ism.hpp"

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
constexpr EnumNames<ism::Rater, 2> kRaterNames{{{
    {ism::Rater::Simple, "simple"},
    {ism::Rater::Apo, "apo"},
}}};

}  // namespace

ism::TrainerParameters read_trainer_parameters(const json& body) {
  reject_unknown_fields(
      body,
      {"use_clustering", "static_break_ratio", "together_ratio", "max_angle_deviation_deg",
       "cluster_confidence_min", "skips", "reference_type", "reference_rule",
       "stable_orientation_deg", "orientation_breaks", "unfold_flips"},
      "");
  ism::TrainerParameters p;
  if (const auto* v = optional_field(body, "use_clustering"))
    p.use_clustering = as_bool(*v, "/use_clustering");
  if (const auto* v = optional_field(body, "static_break_ratio"))
    p.static_break_ratio = as_number(*v, "/static_break_ratio");
  if (const auto* v = optional_field(body, "together_ratio"))
    p.together_ratio = as_number(*v, "/together_ratio");
  if (const auto* v = optional_field(body, "max_angle_deviation_deg")) {
    p.max_angle_deviation_deg = as_number(*v, "/max_angle_deviation_deg");
  }
  if (const auto* v = optional_field(body, "cluster_confidence_min")) {
    p.cluster_confidence_min = as_number(*v, "/cluster_confidence_min");
  }
  if (const auto* v = optional_field(body, "skips"))
    p.skips = static_cast<int>(as_integer(*v, "/skips", 0, 100000));
  if (const auto* v = optional_field(body, "reference_type"))
    p.reference_type = as_string(*v, "/reference_type", 200);
  if (const auto* v = optional_field(body, "reference_rule"))
    p.reference_rule = as_enum(*v, "/reference_rule", kReferenceRuleNames);
  if (const auto* v = optional_field(body, "stable_orientation_deg"))
    p.stable_orientation_deg = as_number(*v, "/stable_orientation_deg");
  if (const auto* v = optional_field(body, "orientation_breaks"))
    p.orientation_breaks = as_bool(*v, "/orientation_breaks");
  if (const auto* v = optional_field(body, "unfold_flips"))
    p.unfold_flips = as_bool(*v, "/unfold_flips");
  p.validate();
  return p;
}

json write_trainer_parameters(const ism::TrainerParameters& p) {
  return {{"use_clustering", p.use_clustering},
          {"static_break_ratio", p.static_break_ratio},
          {"together_ratio", p.together_ratio},
          {"max_angle_deviation_deg", p.max_angle_deviation_deg},
          {"cluster_confidence_min", p.cluster_confidence_min},
          {"skips", p.skips},
          {"reference_type", p.reference_type},
          {"reference_rule", kReferenceRuleNames.name(p.reference_rule)},
          {"stable_orientation_deg", p.stable_orientation_deg},
          {"orientation_breaks", p.orientation_breaks},
          {"unfold_flips", p.unfold_flips}};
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

template <class E, std::size_t N>
E read_enum(const json& body, const char* key, const EnumNames<E, N>& names, E fallback) {
  const auto* v = optional_field(body, key);
  if (!v) return fallback;
  const std::string pointer = std::string("/") + key;
  const auto e = names.parse(as_string(*v, pointer, 40));
  if (!e) throw InvalidArgument(pointer, "must be " + names.choices());
  return *e;
}

void read_number(const json& body, const char* key, double& out) {
  if (const auto* v = optional_field(body, key)) out = as_number(*v, std::string("/") + key);
}

void read_int(const json& body, const char* key, int& out, long long lo, long long hi) {
  if (const auto* v = optional_field(body, key))
    out = static_cast<int>(as_integer(*v, std::string("/") + key, lo, hi));
}

}  // namespace

topology::CombinatorialParameters read_combinatorial_parameters(const json& body) {
  reject_unknown_fields(body,
                        {"trainer",
                         "seed",
                         "search",
                         "start",
                         "deadline_s",
                         "skips",
                         "alpha",
                         "beta",
                         "gamma",
                         "test_sets",
                         "accept",
                         "held_out",
                         "evaluation_snapshots",
                         "predictions",
                         "max_levels",
                         "max_neighbours",
                         "restarts",
                         "record_delta",
                         "temperature",
                         "cooling",
                         "cooling_every",
                         "min_temperature",
                         "max_evaluations"},
                        "");
  topology::CombinatorialParameters p;
  if (const auto* v = optional_field(body, "seed")) {
    const auto seed = static_cast<std::uint64_t>(as_integer(*v, "/seed", 0, (1ll << 53)));
    p.search.seed = seed;
    p.cost.seed = seed;
  }
  p.search.search = read_enum(body, "search", topology::kSearchNames, p.search.search);
  p.search.start = read_enum(body, "start", topology::kStartNames, p.search.start);
  if (p.search.start == topology::Start::Given)
    throw InvalidArgument("/start", "must be random or best_star over HTTP");
  read_int(body, "skips", p.tracks.skips, 0, 100000);
  read_number(body, "alpha", p.cost.alpha);
  read_number(body, "beta", p.cost.beta);
  read_number(body, "gamma", p.cost.gamma);
  read_int(body, "test_sets", p.cost.test_sets, 0, 1000000);
  read_number(body, "accept", p.cost.accept);
  read_int(body, "held_out", p.cost.held_out, 0, 1000000);
  read_int(body, "evaluation_snapshots", p.cost.evaluation_snapshots, 0, 1000000);
  read_int(body, "predictions", p.cost.predictions, 0, 1000000);
  read_int(body, "max_levels", p.cost.max_levels, 0, 1000);
  read_int(body, "max_neighbours", p.search.max_neighbours, 0, 1000000);
  read_int(body, "restarts", p.search.restarts, 0, 1000000);
  read_number(body, "record_delta", p.search.record_delta);
  read_number(body, "temperature", p.search.temperature);
  read_number(body, "cooling", p.search.cooling);
  read_int(body, "cooling_every", p.search.cooling_every, 0, 1000000);
  read_number(body, "min_temperature", p.search.min_temperature);
  read_int(body, "max_evaluations", p.search.max_evaluations, 0, 10000000);
  p.validate();
  return p;
}

json write_combinatorial_parameters(const topology::CombinatorialParameters& p) {
  return {{"trainer", "combinatorial"},
          {"seed", p.search.seed},
          {"search", topology::kSearchNames.name(p.search.search)},
          {"start", topology::kStartNames.name(p.search.start)},
          {"skips", p.tracks.skips},
          {"alpha", p.cost.alpha},
          {"beta", p.cost.beta},
          {"gamma", p.cost.gamma},
          {"test_sets", p.cost.test_sets},
          {"accept", p.cost.accept},
          {"held_out", p.cost.held_out},
          {"evaluation_snapshots", p.cost.evaluation_snapshots},
          {"predictions", p.cost.predictions},
          {"max_levels", p.cost.max_levels},
          {"max_neighbours", p.search.max_neighbours},
          {"restarts", p.search.restarts},
          {"record_delta", p.search.record_delta},
          {"temperature", p.search.temperature},
          {"cooling", p.search.cooling},
          {"cooling_every", p.search.cooling_every},
          {"min_temperature", p.search.min_temperature},
          {"max_evaluations", p.search.max_evaluations}};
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
