#include "server/api/session_codec.hpp"

#include <cmath>

#include "codec/field_table.hpp"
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

// The simulated detector's and motion's settings, each field once (codec/field_table.hpp).
const json_fields::FieldTable<robot_adapters::DetectorModel>& detector_fields() {
  static const auto table =
      json_fields::FieldTable<robot_adapters::DetectorModel>()
          .also("preset")
          .also("range_m")
          .number(
              "position_noise_m", [](auto& d) -> auto& { return d.position_noise_m; })
          .number(
              "orientation_noise_rad", [](auto& d) -> auto& { return d.orientation_noise_rad; })
          .number(
              "invalid_pose_probability",
              [](auto& d) -> auto& { return d.invalid_pose_probability; })
          .number(
              "miss_probability", [](auto& d) -> auto& { return d.miss_probability; })
          .number(
              "edge_miss_probability", [](auto& d) -> auto& { return d.edge_miss_probability; })
          .number(
              "false_positive_rate", [](auto& d) -> auto& { return d.false_positive_rate; });
  return table;
}

const json_fields::FieldTable<robot_adapters::MotionModel>& motion_fields() {
  static const auto table =
      json_fields::FieldTable<robot_adapters::MotionModel>()
          .number(
              "base_position_noise_m", [](auto& m) -> auto& { return m.base_position_noise_m; })
          .number(
              "base_orientation_noise_rad",
              [](auto& m) -> auto& { return m.base_orientation_noise_rad; })
          .number(
              "ptu_noise_rad", [](auto& m) -> auto& { return m.ptu_noise_rad; });
  return table;
}

// `detector`: a preset (default the server's), then the fields that override it.
robot_adapters::DetectorModel read_detector(const json& v, const std::string& ptr) {
  expect_object(v, ptr);
  auto preset = robot_adapters::kDefaultDetectorPreset;
  if (const auto* p = optional_field(v, "preset"))
    preset = as_enum(*p, ptr + "/preset", robot_adapters::kDetectorPresetNames);
  robot_adapters::DetectorModel d = robot_adapters::detector_preset(preset);
  detector_fields().read(v, ptr, d);
  if (const auto* r = optional_field(v, "range_m")) {
    expect_object(*r, ptr + "/range_m");
    if (r->size() > 1000) throw InvalidArgument(ptr + "/range_m", "holds more than 1000 types");
    for (const auto& [type, metres] : r->items()) {
      if (type.empty() || type.size() > 200)  // named by the object: the name is not echoed
        throw InvalidArgument(
            ptr + "/range_m",
            "holds a type name of " + std::to_string(type.size()) + " characters; names are 1–200");
      d.range_m[type] = as_number(metres, pointer_append(ptr + "/range_m", type));
    }
  }
  robot_adapters::validate(d, ptr);
  return d;
}

json write_detector(const robot_adapters::DetectorModel& d) {
  json out = detector_fields().write(d);
  out["range_m"] = d.range_m;
  return out;
}

robot_adapters::MotionModel read_motion(const json& v, const std::string& ptr) {
  expect_object(v, ptr);
  robot_adapters::MotionModel m;
  motion_fields().read(v, ptr, m);
  robot_adapters::validate(m, ptr);
  return m;
}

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
  if (const auto* v = optional_field(r, "confirmations"))
    cfg.world_model.confirmations = static_cast<int>(as_integer(*v, "/confirmations", 1, 5));
  return cfg;
}

robot_adapters::AdapterSpec read_robot_spec(const json& robot) {
  using robot_adapters::AdapterKind;
  reject_unknown_fields(
      robot,
      {"adapter", "start", "url", "timeout_s", "retries", "capabilities", "detector", "motion"},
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
  spec.detector = robot_adapters::detector_preset(robot_adapters::kDefaultDetectorPreset);
  if (only_for("detector", {AdapterKind::Sim}))
    spec.detector = read_detector(robot["detector"], "/robot/detector");
  if (only_for("motion", {AdapterKind::Sim}))
    spec.motion = read_motion(robot["motion"], "/robot/motion");
  if (only_for("capabilities", {AdapterKind::External})) {
    try {
      spec.capabilities = robot_protocol::read_capabilities(robot["capabilities"]);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("/robot/capabilities" + e.pointer(), e.what());
    }
  }
  return spec;
}

SessionSpec read_session_spec(const json& r) {
  expect_object(r, "");
  reject_unknown_fields(r,
                        {"environment", "categories", "robot", "mode", "limits", "required_scenes",
                         "seed", "rater", "sample_size", "initial_detection", "confirmations"},
                        "");
  SessionSpec spec;
  // In this order: a bad setting is named before a missing robot.
  spec.config = read_session_config(r);
  spec.environment = as_string(require_field(r, "environment", ""), "/environment", 200);
  spec.robot = read_robot_spec(require_field(r, "robot", ""));
  if (const auto* cats = optional_field(r, "categories")) {
    const auto& list = as_array(*cats, "/categories", 1000);
    for (std::size_t i = 0; i < list.size(); ++i)
      spec.categories.push_back(as_string(list[i], pointer_append("/categories", i), 200));
    if (spec.categories.empty())
      throw InvalidArgument("/categories",
                            "names no category (leave it out to search for every category with a "
                            "model)");
  }
  return spec;
}

namespace {

json write_robot_spec(const robot_adapters::AdapterSpec& r) {
  using robot_adapters::AdapterKind;
  json out = {{"adapter", robot_adapters::adapter_kind_name(r.kind)}};
  if (r.start) out["start"] = write_robot_configuration(*r.start);
  if (r.kind == AdapterKind::Sim) {
    out["detector"] = write_detector(r.detector);
    out["motion"] = motion_fields().write(r.motion);
  }
  if (r.kind == AdapterKind::Http) {
    out["url"] = r.url;
    out["retries"] = r.retries;
  }
  if (r.kind != AdapterKind::Sim) out["timeout_s"] = r.timeout_s;
  if (r.kind == AdapterKind::External && r.capabilities)
    out["capabilities"] = robot_protocol::write_capabilities(*r.capabilities);
  return out;
}

}  // namespace

json write_session_spec(const SessionSpec& spec) {
  const auto& c = spec.config;
  json required = json::array();
  for (const auto& g : c.required_scenes)
    required.push_back({{"categories", g.categories}, {"min_confidence", g.min_confidence}});
  json out = {{"environment", spec.environment},
              {"robot", write_robot_spec(spec.robot)},
              {"mode", std::string(kSearchModeNames.name(c.mode))},
              {"limits",
               {{"max_views", c.limits.max_views},
                {"max_robot_seconds", c.limits.max_robot_seconds},
                {"max_wall_seconds", c.limits.max_wall_seconds}}},
              {"required_scenes", std::move(required)},
              {"seed", c.seed},
              {"rater", std::string(kRaterNames.name(c.recognition.rater))},
              {"sample_size", c.prediction.sample_size},
              {"initial_detection", c.initial_detection}};
  // Absent: chosen by the robot when the session starts (search::choose_confirmations).
  if (c.world_model.confirmations > 0) out["confirmations"] = c.world_model.confirmations;
  if (!spec.categories.empty()) out["categories"] = spec.categories;
  return out;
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
          {"environment", row.environment},
          {"state", row.state},
          {"outcome", row.outcome ? json(*row.outcome) : json(nullptr)},
          {"steps", row.steps},
          {"created_at", row.created_at},
          {"updated_at", row.updated_at}};
}

namespace {

json write_required(const search::RequiredSceneStatus& g) {
  return {{"categories", g.group.categories},
          {"min_confidence", g.group.min_confidence},
          {"met", g.met},
          {"best", g.best_category.empty() ? json(nullptr)
                                           : json{{"category", g.best_category},
                                                  {"confidence", g.best_confidence},
                                                  {"all_found", g.best_all_found}}},
          {"confidence_short_by", std::max(0.0, g.group.min_confidence - g.best_confidence)}};
}

json write_category_state(const CategoryState& c) {
  json best = nullptr;
  if (c.best)
    best = {{"id", c.best->id},
            {"confidence", c.best->confidence},
            {"reference_pose", write_pose(c.best->reference_pose)}};
  return {{"confidence", c.confidence},
          {"all_found", c.all_found},
          {"instance_complete", c.instance_complete},
          {"best", std::move(best)}};
}

}  // namespace

json write_session_state(const SessionState& s) {
  json found = json::array();
  for (const auto& o : s.found) found.push_back(write_observation(o));
  json missing = json::array();
  for (const auto& m : s.missing)
    missing.push_back({{"type", m.type}, {"id", m.id}, {"count", m.count}});
  json required = json::array();
  for (const auto& g : s.required) required.push_back(write_required(g));
  json categories = json::object();
  for (const auto& [name, c] : s.categories) categories[name] = write_category_state(c);
  json views = json::array();
  for (const auto& v : s.views)
    views.push_back({{"pose", write_pose(v.pose)},
                     {"searched_types", v.searched_types},
                     {"found_types", v.found_types},
                     {"robot_seconds", v.robot_seconds}});
  const auto& st = s.statistics;
  json compute = json::object();
  for (const auto& [state, ms] : st.compute_ms) compute[state] = ms;
  const bool finished = s.outcome != search::Outcome::None;
  return {{"state", search::state_name(s.state)},
          {"outcome", finished ? json(search::outcome_name(s.outcome)) : json(nullptr)},
          {"reason", finished && !s.reason.empty() ? json(s.reason) : json(nullptr)},
          {"steps", s.steps},
          {"found_objects", std::move(found)},
          {"missing_objects", std::move(missing)},
          {"required_scenes", std::move(required)},
          {"instances", std::move(categories)},
          {"views", std::move(views)},
          {"predictions", s.predictions},
          {"statistics",
           {{"views", st.views},
            {"robot_seconds", st.robot_seconds},
            {"distance_m", st.distance_m},
            {"compute_ms", std::move(compute)}}}};
}

namespace {

std::vector<std::string> read_strings(const json& v, const std::string& ptr) {
  std::vector<std::string> out;
  const auto& list = as_array(v, ptr, 100000);
  for (std::size_t i = 0; i < list.size(); ++i)
    out.push_back(as_string(list[i], pointer_append(ptr, i), 200));
  return out;
}

search::RequiredSceneStatus read_required(const json& v, const std::string& p) {
  search::RequiredSceneStatus g;
  g.group.categories = read_strings(require_field(v, "categories", p), p + "/categories");
  g.group.min_confidence = as_number(require_field(v, "min_confidence", p), p + "/min_confidence");
  g.met = as_bool(require_field(v, "met", p), p + "/met");
  const json& best = require_field(v, "best", p);
  if (!best.is_null()) {
    g.best_category = as_string(require_field(best, "category", p + "/best"), p + "/best/category");
    g.best_confidence =
        as_number(require_field(best, "confidence", p + "/best"), p + "/best/confidence");
    g.best_all_found =
        as_bool(require_field(best, "all_found", p + "/best"), p + "/best/all_found");
  }
  return g;
}

CategoryState read_category_state(const json& v, const std::string& p) {
  CategoryState c;
  c.confidence = as_number(require_field(v, "confidence", p), p + "/confidence");
  c.all_found = as_bool(require_field(v, "all_found", p), p + "/all_found");
  c.instance_complete = as_bool(require_field(v, "instance_complete", p), p + "/instance_complete");
  const json& best = require_field(v, "best", p);
  if (!best.is_null()) {
    const std::string b = p + "/best";
    c.best =
        BestInstance{as_string(require_field(best, "id", b), b + "/id"),
                     as_number(require_field(best, "confidence", b), b + "/confidence"),
                     read_pose(require_field(best, "reference_pose", b), b + "/reference_pose")};
  }
  return c;
}

VisitedView read_visited_view(const json& v, const std::string& p) {
  return {read_pose(require_field(v, "pose", p), p + "/pose"),
          read_strings(require_field(v, "searched_types", p), p + "/searched_types"),
          read_strings(require_field(v, "found_types", p), p + "/found_types"),
          as_number(require_field(v, "robot_seconds", p), p + "/robot_seconds")};
}

search::SessionStatistics read_statistics(const json& v) {
  search::SessionStatistics st;
  st.views = static_cast<int>(
      as_integer(require_field(v, "views", "/statistics"), "/statistics/views", 0, 1 << 30));
  st.robot_seconds =
      as_number(require_field(v, "robot_seconds", "/statistics"), "/statistics/robot_seconds");
  st.distance_m =
      as_number(require_field(v, "distance_m", "/statistics"), "/statistics/distance_m");
  const json& compute = require_field(v, "compute_ms", "/statistics");
  expect_object(compute, "/statistics/compute_ms");
  for (const auto& [state, ms] : compute.items())
    st.compute_ms[state] = as_number(ms, pointer_append("/statistics/compute_ms", state));
  return st;
}

// Each element of the array `key` of `v`, read by `read`.
template <class T, class Read>
std::vector<T> read_each(const json& v, const char* key, Read read) {
  const std::string p = std::string("/") + key;
  const auto& list = as_array(require_field(v, key, ""), p, 1000000);
  std::vector<T> out;
  for (std::size_t i = 0; i < list.size(); ++i) out.push_back(read(list[i], pointer_append(p, i)));
  return out;
}

}  // namespace

SessionState read_session_state(const json& v) {
  expect_object(v, "");
  SessionState s;
  s.state = as_enum(require_field(v, "state", ""), "/state", search::kStateNames);
  if (const json& o = require_field(v, "outcome", ""); !o.is_null())
    s.outcome = as_enum(o, "/outcome", search::kOutcomeNames);
  if (const json& r = require_field(v, "reason", ""); !r.is_null())
    s.reason = as_string(r, "/reason");
  s.steps = static_cast<int>(as_integer(require_field(v, "steps", ""), "/steps", 0, 1 << 30));
  s.found = read_each<scene::ObjectObservation>(v, "found_objects", read_observation);
  s.missing =
      read_each<MissingObject>(v, "missing_objects", [](const json& m, const std::string& p) {
        return MissingObject{
            as_string(require_field(m, "type", p), p + "/type"),
            as_string(require_field(m, "id", p), p + "/id"),
            static_cast<int>(as_integer(require_field(m, "count", p), p + "/count", 0, 1 << 30))};
      });
  s.required = read_each<search::RequiredSceneStatus>(v, "required_scenes", read_required);
  const json& categories = require_field(v, "instances", "");
  expect_object(categories, "/instances");
  for (const auto& [name, c] : categories.items())
    s.categories[name] = read_category_state(c, pointer_append("/instances", name));
  s.views = read_each<VisitedView>(v, "views", read_visited_view);
  s.predictions = static_cast<std::size_t>(
      as_integer(require_field(v, "predictions", ""), "/predictions", 0, 1ll << 40));
  s.statistics = read_statistics(require_field(v, "statistics", ""));
  return s;
}

json write_session(const SessionView& v) {
  json out = write_session_state(v.state);
  json request = json::parse(v.request, nullptr, false);
  out["id"] = v.id;
  out["running"] = v.running;
  out["interrupted"] = v.interrupted;
  out["resumable"] = v.resumable();
  out["pending"] = v.pending ? robot_adapters::write_pending_command(*v.pending) : json(nullptr);
  out["request"] = request.is_object() ? std::move(request) : json::object();
  return out;
}

}  // namespace asr::server
