#include "server/codecs_ism.hpp"

#include <cmath>

#include "engine/common/error.hpp"
#include "server/codecs.hpp"

namespace asr::server {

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
  if (const auto* v = optional_field(body, "reference_rule")) {
    const std::string rule = as_string(*v, "/reference_rule", 40);
    if (rule == "stable_orientation")
      p.reference_rule = ism::ReferenceRule::StableOrientation;
    else if (rule == "original")
      p.reference_rule = ism::ReferenceRule::Original;
    else
      throw InvalidArgument("/reference_rule", "must be stable_orientation or original");
  }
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
          {"reference_rule",
           p.reference_rule == ism::ReferenceRule::Original ? "original" : "stable_orientation"},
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
  return {{"category", category},
          {"source", rec.source},
          {"created_at", rec.created_at},
          {"parameters", params},
          {"root", t.root},
          {"height", t.height()},
          {"ism_count", t.isms.size()},
          {"vote_count", t.vote_count()},
          {"objects", std::move(objects)},
          {"isms", std::move(isms)}};
}

ism::RecognitionParameters read_recognition_parameters(const json& body) {
  ism::RecognitionParameters p;
  if (const auto* v = optional_field(body, "rater")) {
    const std::string r = as_string(*v, "/rater", 20);
    if (r == "simple")
      p.rater = ism::Rater::Simple;
    else if (r == "apo")
      p.rater = ism::Rater::Apo;
    else
      throw InvalidArgument("/rater", "must be 'simple' or 'apo'");
  }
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

}  // namespace asr::server
