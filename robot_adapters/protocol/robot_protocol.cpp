#include "robot_adapters/protocol/robot_protocol.hpp"

#include "engine/common/error.hpp"

namespace asr::robot_protocol {

using namespace json_fields;

namespace {

double non_negative(const json& v, const std::string& ptr) {
  const double d = as_number(v, ptr);
  if (d < 0) throw InvalidArgument(ptr, "must be ≥ 0");
  return d;
}

double positive(const json& v, const std::string& ptr) {
  const double d = as_number(v, ptr);
  if (!(d > 0)) throw InvalidArgument(ptr, "must be > 0");
  return d;
}

std::vector<std::string> read_types(const json& v, const std::string& ptr) {
  const auto& arr = as_array(v, ptr, kMaxTypes);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < arr.size(); ++i)
    out.push_back(as_string(arr[i], pointer_append(ptr, i), 200));
  return out;
}

json write_robot(const robot::RobotDescription& r) {
  return {{"pan_min_rad", r.pan_min_rad},
          {"pan_max_rad", r.pan_max_rad},
          {"tilt_min_rad", r.tilt_min_rad},
          {"tilt_max_rad", r.tilt_max_rad},
          {"head_height_m", r.head_height_m},
          {"stereo_baseline_m", r.stereo_baseline_m},
          {"camera_forward_m", r.camera_forward_m},
          {"camera_up_m", r.camera_up_m},
          {"pan_axis_offset_m", {r.pan_axis_offset_m.x(), r.pan_axis_offset_m.y()}},
          {"view_distance_m", r.view_distance_m}};
}

robot::RobotDescription read_robot(const json& v, const std::string& p) {
  reject_unknown_fields(v,
                        {"pan_min_rad", "pan_max_rad", "tilt_min_rad", "tilt_max_rad",
                         "head_height_m", "stereo_baseline_m", "camera_forward_m", "camera_up_m",
                         "pan_axis_offset_m", "view_distance_m"},
                        p);
  robot::RobotDescription r = robot::RobotDescription::mild();
  auto num = [&](const char* key, double& out) {
    if (const auto* f = optional_field(v, key)) out = as_number(*f, pointer_append(p, key));
  };
  num("pan_min_rad", r.pan_min_rad);
  num("pan_max_rad", r.pan_max_rad);
  num("tilt_min_rad", r.tilt_min_rad);
  num("tilt_max_rad", r.tilt_max_rad);
  num("head_height_m", r.head_height_m);
  num("stereo_baseline_m", r.stereo_baseline_m);
  num("camera_forward_m", r.camera_forward_m);
  num("camera_up_m", r.camera_up_m);
  num("view_distance_m", r.view_distance_m);
  if (const auto* o = optional_field(v, "pan_axis_offset_m")) {
    const std::string op = p + "/pan_axis_offset_m";
    const auto& a = as_array(*o, op, 2);
    if (a.size() != 2) throw InvalidArgument(op, "must be an array [x, y]");
    r.pan_axis_offset_m = {as_number(a[0], op + "/0"), as_number(a[1], op + "/1")};
  }
  try {
    r.validate();
  } catch (const InvalidArgument& e) {  // validate() names the API's fields; name ours
    throw InvalidArgument(p, e.what());
  }
  return r;
}

json write_frustum(const geometry::Frustum& f) {
  return {
      {"fovx_rad", f.fovx_rad}, {"fovy_rad", f.fovy_rad}, {"ncp_m", f.ncp_m}, {"fcp_m", f.fcp_m}};
}

geometry::Frustum read_frustum(const json& v, const std::string& p) {
  reject_unknown_fields(v, {"fovx_rad", "fovy_rad", "ncp_m", "fcp_m"}, p);
  geometry::Frustum f;
  f.fovx_rad = positive(require_field(v, "fovx_rad", p), p + "/fovx_rad");
  f.fovy_rad = positive(require_field(v, "fovy_rad", p), p + "/fovy_rad");
  f.ncp_m = positive(require_field(v, "ncp_m", p), p + "/ncp_m");
  f.fcp_m = positive(require_field(v, "fcp_m", p), p + "/fcp_m");
  if (f.fovx_rad >= 3.1 || f.fovy_rad >= 3.1)
    throw InvalidArgument(p, "fields of view must be < π");
  if (f.fcp_m <= f.ncp_m) throw InvalidArgument(p + "/fcp_m", "must be > ncp_m");
  return f;
}

}  // namespace

json write_capabilities(const search::RobotCapabilities& c) {
  return {{"protocol_version", kVersion},
          {"name", c.name},
          {"robot", write_robot(c.robot)},
          {"frustum", write_frustum(c.frustum)},
          {"speeds",
           {{"base_m_s", c.base_speed_m_s},
            {"base_rad_s", c.base_rot_speed_rad_s},
            {"ptu_rad_s", c.ptu_speed_rad_s}}},
          {"detectable_types", c.detectable_types},
          {"exact_detector", c.exact_detector}};
}

search::RobotCapabilities read_capabilities(const json& v) {
  reject_unknown_fields(v,
                        {"protocol_version", "name", "robot", "frustum", "speeds",
                         "detectable_types", "exact_detector"},
                        "");
  search::RobotCapabilities c;
  const long long version =
      as_integer(require_field(v, "protocol_version", ""), "/protocol_version", 1, 1000);
  if (version != kVersion)
    throw InvalidArgument("/protocol_version",
                          "protocol version " + std::to_string(version) + " is not supported (1)");
  if (const auto* n = optional_field(v, "name")) c.name = as_string(*n, "/name", 200);
  if (const auto* r = optional_field(v, "robot")) c.robot = read_robot(*r, "/robot");
  if (const auto* f = optional_field(v, "frustum")) c.frustum = read_frustum(*f, "/frustum");
  if (const auto* s = optional_field(v, "speeds")) {
    reject_unknown_fields(*s, {"base_m_s", "base_rad_s", "ptu_rad_s"}, "/speeds");
    if (const auto* x = optional_field(*s, "base_m_s"))
      c.base_speed_m_s = positive(*x, "/speeds/base_m_s");
    if (const auto* x = optional_field(*s, "base_rad_s"))
      c.base_rot_speed_rad_s = positive(*x, "/speeds/base_rad_s");
    if (const auto* x = optional_field(*s, "ptu_rad_s"))
      c.ptu_speed_rad_s = positive(*x, "/speeds/ptu_rad_s");
  }
  if (const auto* t = optional_field(v, "detectable_types"))
    c.detectable_types = read_types(*t, "/detectable_types");
  if (const auto* e = optional_field(v, "exact_detector"))
    c.exact_detector = as_bool(*e, "/exact_detector");
  c.deterministic = false;  // a robot in another process keeps its own state
  return c;
}

json write_state(const search::RobotState& s, const robot::RobotDescription& robot,
                 const std::string& timestamp) {
  return {{"configuration", write_robot_configuration(s.configuration)},
          {"view", write_pose(s.view)},
          {"left_camera", write_pose(robot::left_camera_pose(robot, s.view))},
          {"right_camera", write_pose(robot::right_camera_pose(robot, s.view))},
          {"timestamp", timestamp}};
}

robot::RobotConfiguration read_state(const json& v) {
  expect_object(v, "");
  // The camera poses are informative: sessions derive them from the configuration with the
  // kinematics the robot declared.
  return read_robot_configuration(require_field(v, "configuration", ""), "/configuration");
}

json write_move_request(const robot::RobotConfiguration& goal) {
  return {{"goal", write_robot_configuration(goal)}};
}

robot::RobotConfiguration read_move_request(const json& v) {
  reject_unknown_fields(v, {"goal"}, "");
  return read_robot_configuration(require_field(v, "goal", ""), "/goal");
}

json write_move_result(const search::MoveResult& m) {
  json out = {{"reached", m.reached},
              {"configuration", write_robot_configuration(m.configuration)},
              {"seconds", m.seconds}};
  if (!m.error.empty()) out["error"] = m.error;
  return out;
}

search::MoveResult read_move_result(const json& v, const std::string& p) {
  expect_object(v, p);  // a 422 problem carries these next to its own fields
  search::MoveResult m;
  m.reached = as_bool(require_field(v, "reached", p), p + "/reached");
  m.configuration =
      read_robot_configuration(require_field(v, "configuration", p), p + "/configuration");
  m.seconds = non_negative(require_field(v, "seconds", p), p + "/seconds");
  if (const auto* e = optional_field(v, "error")) m.error = as_string(*e, p + "/error", 2000);
  if (const auto* d = optional_field(v, "detail"); d && m.error.empty())
    m.error = as_string(*d, p + "/detail", 2000);
  return m;
}

json write_detect_request(const std::vector<std::string>& types) {
  return {{"types", types}};
}

std::vector<std::string> read_detect_request(const json& v) {
  reject_unknown_fields(v, {"types"}, "");
  return read_types(require_field(v, "types", ""), "/types");
}

json write_detection_result(const search::DetectionResult& d) {
  json objects = json::array();
  for (const auto& o : d.objects) {
    objects.push_back({{"type", o.type},
                       {"id", o.instance_id},
                       {"pose", write_pose(o.pose)},
                       {"confidence", o.confidence}});
  }
  return {{"objects", std::move(objects)}, {"seconds", d.seconds}};
}

search::DetectionResult read_detection_result(const json& v, const std::string& p) {
  reject_unknown_fields(v, {"objects", "seconds"}, p);
  search::DetectionResult d;
  d.seconds = non_negative(require_field(v, "seconds", p), p + "/seconds");
  const std::string op = p + "/objects";
  const auto& arr = as_array(require_field(v, "objects", p), op, kMaxDetections);
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const std::string q = pointer_append(op, i);
    reject_unknown_fields(arr[i], {"type", "id", "pose", "confidence"}, q);
    search::Detection o;
    o.type = as_string(require_field(arr[i], "type", q), q + "/type", 200);
    if (const auto* id = optional_field(arr[i], "id"))
      o.instance_id = as_string(*id, q + "/id", 200);
    o.pose = read_pose(require_field(arr[i], "pose", q), q + "/pose");
    if (const auto* c = optional_field(arr[i], "confidence")) {
      o.confidence = as_number(*c, q + "/confidence");
      if (o.confidence < 0 || o.confidence > 1)
        throw InvalidArgument(q + "/confidence", "must be in [0, 1]");
    }
    d.objects.push_back(std::move(o));
  }
  return d;
}

}  // namespace asr::robot_protocol
