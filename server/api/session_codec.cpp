#include "server/api/session_codec.hpp"

#include <cmath>

#include "engine/common/error.hpp"
#include "robot_adapters/protocol/robot_protocol.hpp"
#include "server/api/codecs.hpp"
#include "server/api/codecs_ism.hpp"

namespace asr::server {

namespace {

constexpr EnumNames<search::SearchMode, 3> kSearchModeNames{{{
    {search::SearchMode::Combined, "combined"},
    {search::SearchMode::Indirect, "indirect"},
    {search::SearchMode::Direct, "direct"},
}}};

}  // namespace

search::SessionConfig read_session_config(const json& r) {
  search::SessionConfig cfg;
  if (const auto* m = optional_field(r, "mode")) cfg.mode = as_enum(*m, "/mode", kSearchModeNames);
  if (const auto* l = optional_field(r, "limits")) {
    reject_unknown_fields(*l, {"max_views", "max_robot_seconds", "max_wall_seconds"}, "/limits");
    if (const auto* v = optional_field(*l, "max_views"))
      cfg.limits.max_views = static_cast<int>(as_integer(*v, "/limits/max_views", 0, 100000));
    if (const auto* v = optional_field(*l, "max_robot_seconds"))
      cfg.limits.max_robot_seconds = as_number(*v, "/limits/max_robot_seconds");
    if (const auto* v = optional_field(*l, "max_wall_seconds"))
      cfg.limits.max_wall_seconds = as_number(*v, "/limits/max_wall_seconds");
    if (cfg.limits.max_robot_seconds < 0)
      throw InvalidArgument("/limits/max_robot_seconds", "must be ≥ 0");
    if (cfg.limits.max_wall_seconds < 0)
      throw InvalidArgument("/limits/max_wall_seconds", "must be ≥ 0");
  }
  if (const auto* req = optional_field(r, "required_scenes")) {
    const auto& arr = as_array(*req, "/required_scenes", 100);
    for (std::size_t i = 0; i < arr.size(); ++i) {
      const std::string p = pointer_append("/required_scenes", i);
      reject_unknown_fields(arr[i], {"category", "categories", "min_confidence"}, p);
      search::RequiredScene g;
      if (const auto* c = optional_field(arr[i], "category"))
        g.categories.push_back(as_string(*c, p + "/category", 200));
      if (const auto* cs = optional_field(arr[i], "categories")) {
        const auto& list = as_array(*cs, p + "/categories", 1000);
        for (std::size_t k = 0; k < list.size(); ++k)
          g.categories.push_back(as_string(list[k], pointer_append(p + "/categories", k), 200));
      }
      if (g.categories.empty()) throw InvalidArgument(p, "needs a category or categories");
      if (const auto* mc = optional_field(arr[i], "min_confidence"))
        g.min_confidence = as_number(*mc, p + "/min_confidence");
      if (g.min_confidence < 0.0 || g.min_confidence > 1.0)
        throw InvalidArgument(p + "/min_confidence", "must be in [0, 1]");
      cfg.required_scenes.push_back(std::move(g));
    }
  }
  if (const auto* s = optional_field(r, "seed"))
    cfg.seed = static_cast<std::uint64_t>(as_integer(*s, "/seed", 0, 1ll << 62));
  cfg.recognition = read_recognition_parameters(r);  // "rater" (other fields are not accepted here)
  if (const auto* v = optional_field(r, "sample_size"))
    cfg.prediction.sample_size =
        static_cast<int>(as_integer(*v, "/sample_size", 1, prediction::kMaxSampleSize));
  if (const auto* v = optional_field(r, "initial_detection"))
    cfg.initial_detection = as_bool(*v, "/initial_detection");
  return cfg;
}

robot_adapters::AdapterSpec read_robot_spec(const json& robot) {
  using robot_adapters::AdapterKind;
  reject_unknown_fields(robot, {"adapter", "start", "url", "timeout_s", "retries", "capabilities"},
                        "/robot");
  const std::string name =
      as_string(require_field(robot, "adapter", "/robot"), "/robot/adapter", 20);
  const auto kind = robot_adapters::adapter_kind_from(name);
  if (!kind) throw InvalidArgument("/robot/adapter", "must be sim, http or external");
  robot_adapters::AdapterSpec spec;
  spec.kind = *kind;
  spec.timeout_s = spec.kind == AdapterKind::External ? 3600.0 : 10.0;
  auto only_for = [&](const char* field, std::initializer_list<AdapterKind> kinds) {
    if (!optional_field(robot, field)) return false;
    for (auto k : kinds) {
      if (k == spec.kind) return true;
    }
    throw InvalidArgument(std::string("/robot/") + field,
                          std::string("is not a setting of the ") + name + " adapter");
  };
  if (only_for("start", {AdapterKind::Sim, AdapterKind::External}))
    spec.start = read_robot_configuration(robot["start"], "/robot/start");
  if (spec.kind == AdapterKind::Sim && !spec.start)
    throw InvalidArgument("/robot/start", "required field is missing");
  if (only_for("url", {AdapterKind::Http})) spec.url = as_string(robot["url"], "/robot/url", 2000);
  if (spec.kind == AdapterKind::Http && spec.url.empty())
    throw InvalidArgument("/robot/url", "required field is missing");
  if (only_for("timeout_s", {AdapterKind::Http, AdapterKind::External})) {
    spec.timeout_s = as_number(robot["timeout_s"], "/robot/timeout_s");
    if (!(spec.timeout_s > 0) || spec.timeout_s > 86400)
      throw InvalidArgument("/robot/timeout_s", "must be in (0, 86400] seconds");
  }
  if (only_for("retries", {AdapterKind::Http}))
    spec.retries = static_cast<int>(as_integer(robot["retries"], "/robot/retries", 0, 10));
  if (only_for("capabilities", {AdapterKind::External})) {
    try {
      spec.capabilities = robot_protocol::read_capabilities(robot["capabilities"]);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("/robot/capabilities" + e.pointer(), e.what());
    }
  }
  return spec;
}

json write_session_events(const std::vector<storage::SessionEventRow>& rows) {
  json out = json::array();
  for (const auto& e : rows) {
    json details = json::parse(e.details, nullptr, false);
    out.push_back({{"id", e.id},
                   {"kind", e.kind},
                   {"from_state", e.from_state},
                   {"to_state", e.to_state},
                   {"message", e.message},
                   {"created_at", e.created_at},
                   {"details", details.is_object() ? details : json::object()}});
  }
  return out;
}

std::string write_session_event_text(const storage::SessionEventRow& e) {
  // nlohmann writes keys in order: created_at, details, from_state, id, kind, message, to_state.
  const auto text = [](const std::string& s) {
    return json(s).dump(-1, ' ', false, json::error_handler_t::replace);
  };
  const bool object = e.details.size() >= 2 && e.details.front() == '{' && e.details.back() == '}';
  return "{\"created_at\":" + text(e.created_at) + ",\"details\":" + (object ? e.details : "{}") +
         ",\"from_state\":" + text(e.from_state) + ",\"id\":" + std::to_string(e.id) +
         ",\"kind\":" + text(e.kind) + ",\"message\":" + text(e.message) +
         ",\"to_state\":" + text(e.to_state) + "}";
}

namespace {

// Millimetres and milliradians are what a viewer draws; the cloud stays small.
double rounded(double v, double unit) {
  return std::round(v / unit) * unit;
}

json write_cloud(const std::vector<nbv::NbvPrediction>& cloud) {
  std::vector<std::string> types;
  std::map<std::string, int> index;
  json points = json::array(), lines = json::array();
  for (const auto& p : cloud) {
    auto [it, added] = index.emplace(p.type, static_cast<int>(types.size()));
    if (added) types.push_back(p.type);
    std::uint32_t mask = 0;
    json dirs = json::array();
    for (std::size_t i = 0; i < p.lines.size() && i < 32; ++i) {
      mask |= (p.active[i] ? 1u : 0u) << i;
      dirs.push_back({rounded(p.lines[i].x(), 1e-3), rounded(p.lines[i].y(), 1e-3),
                      rounded(p.lines[i].z(), 1e-3)});
    }
    points.push_back({it->second, rounded(p.position.x(), 1e-3), rounded(p.position.y(), 1e-3),
                      rounded(p.position.z(), 1e-3), mask});
    lines.push_back(std::move(dirs));
  }
  return {{"types", types}, {"points", std::move(points)}, {"lines", std::move(lines)}};
}

json write_planned(const nbv::NbvResult& r) {
  return {{"utility", r.utility},
          {"utility_max", r.utility_max},
          {"rating", r.rating},
          {"costs",
           {{"base_translation", r.costs.base_translation},
            {"base_rotation", r.costs.base_rotation},
            {"ptu", r.costs.ptu},
            {"recognition", r.costs.recognition}}},
          {"iterations", r.iterations},
          {"candidates_evaluated", r.candidates_evaluated},
          {"predictions_used", r.predictions_used}};
}

}  // namespace

json write_event_details(const search::EventDetails& d) {
  json out = {{"robot_seconds", d.robot_seconds}};
  if (d.configuration) out["configuration"] = write_robot_configuration(*d.configuration);
  if (d.view) out["view"] = write_pose(*d.view);
  if (!d.cameras.empty()) {
    out["cameras"] = json::array();
    for (const auto& c : d.cameras) out["cameras"].push_back(write_pose(c));
  }
  if (!d.types.empty()) out["types"] = d.types;
  if (!d.found.empty()) {
    out["found"] = json::array();
    for (const auto& o : d.found) out["found"].push_back(write_observation(o));
  }
  if (!d.confidences.empty()) out["confidences"] = d.confidences;
  if (!d.confidences.empty()) out["complete"] = d.complete;
  if (!d.cloud.empty()) out["cloud"] = write_cloud(d.cloud);
  if (!d.active_lines.empty()) out["active_lines"] = d.active_lines;
  if (d.planned) out["planned"] = write_planned(*d.planned);
  if (d.frustum)
    out["frustum"] = {{"fovx_deg", geometry::rad_to_deg(d.frustum->fovx_rad)},
                      {"fovy_deg", geometry::rad_to_deg(d.frustum->fovy_rad)},
                      {"ncp_m", d.frustum->ncp_m},
                      {"fcp_m", d.frustum->fcp_m}};
  return out;
}

json write_session_row(const storage::SessionRow& row) {
  return {{"id", row.id},
          {"state", row.state},
          {"outcome", row.outcome ? json(*row.outcome) : json(nullptr)},
          {"steps", row.steps},
          {"created_at", row.created_at},
          {"updated_at", row.updated_at}};
}

json write_session(const SessionView& v) {
  const auto& sess = v.session;
  json found = json::array();
  for (const auto& o : sess.world_model().found_objects()) found.push_back(write_observation(o));
  json scenes = json::object();
  for (const auto& [cat, st] : sess.scenes()) {
    json best = nullptr;
    if (st.best)
      best = {{"id", st.best->id},
              {"confidence", st.best->confidence},
              {"reference_pose", write_pose(st.best->reference_pose)}};
    scenes[cat] = {{"confidence", st.confidence},
                   {"all_found", st.all_found},
                   {"instance_complete", st.instance_complete},
                   {"best", best}};
  }
  json views = json::array();
  for (const auto& vp : sess.world_model().viewports()) {
    views.push_back({{"pose", write_pose(vp.view)},
                     {"searched_types", vp.searched_types},
                     {"found_types", vp.found_types},
                     {"robot_seconds", vp.robot_seconds}});
  }
  json required = json::array();
  for (const auto& g : sess.required_scenes()) {
    required.push_back(
        {{"categories", g.group.categories},
         {"min_confidence", g.group.min_confidence},
         {"met", g.met},
         {"best", g.best_category.empty() ? json(nullptr)
                                          : json{{"category", g.best_category},
                                                 {"confidence", g.best_confidence},
                                                 {"all_found", g.best_all_found}}},
         {"confidence_short_by", std::max(0.0, g.group.min_confidence - g.best_confidence)}});
  }
  json missing = json::array();
  for (const auto& [key, n] : sess.world_model().missing())
    missing.push_back({{"type", key.type}, {"id", key.instance_id}, {"count", n}});
  const auto& st = sess.statistics();
  json compute = json::object();
  for (const auto& [state, ms] : st.compute_ms) compute[state] = ms;
  const bool finished = sess.outcome() != search::Outcome::None;
  return {
      {"id", v.id},
      {"state", search::state_name(sess.state())},
      {"outcome", finished ? json(search::outcome_name(sess.outcome())) : json(nullptr)},
      {"reason", finished && !sess.reason().empty() ? json(sess.reason()) : json(nullptr)},
      {"running", v.running},
      {"interrupted", false},
      {"resumable", sess.suspended()},
      {"pending", v.pending ? robot_adapters::write_pending_command(*v.pending) : json(nullptr)},
      {"steps", sess.steps()},
      {"found_objects", std::move(found)},
      {"missing_objects", std::move(missing)},
      {"required_scenes", std::move(required)},
      {"instances", std::move(scenes)},
      {"views", std::move(views)},
      {"predictions", sess.predictions()},
      {"statistics",
       {{"views", st.views},
        {"robot_seconds", st.robot_seconds},
        {"distance_m", st.distance_m},
        {"compute_ms", compute}}},
      {"request", v.request}};
}

json session_record(const json& resource) {
  json record = resource;
  for (const char* process : {"id", "request", "running", "interrupted", "pending"})
    record.erase(process);
  record["record_version"] = kSessionRecordVersion;
  return record;
}

std::optional<json> session_from_record(const storage::SessionRow& row) {
  json record = json::parse(row.summary, nullptr, false);
  if (!record.is_object() || !record.contains("record_version") ||
      record["record_version"] != kSessionRecordVersion)
    return std::nullopt;
  record.erase("record_version");
  json request = json::parse(row.request, nullptr, false);
  // A run was in progress when the server stopped: `run` (or the resumer at start) goes on.
  const bool interrupted = row.running && !row.outcome;
  record["id"] = row.id;
  record["request"] = request.is_object() ? request : json::object();
  record["running"] = false;
  record["interrupted"] = interrupted;
  record["resumable"] = record.value("resumable", false) || interrupted;
  record["pending"] = nullptr;
  return record;
}

}  // namespace asr::server
