#include "codec/geometry_json.hpp"

#include <cmath>
#include <utility>

#include "engine/common/error.hpp"

namespace asr::json_fields {

Eigen::Vector3d read_vec3(const json& v, const std::string& ptr) {
  const auto& a = as_array(v, ptr, 3);
  if (a.size() != 3) throw InvalidArgument(ptr, "must be an array of 3 numbers");
  return Eigen::Vector3d(as_number(a[0], ptr + "/0"), as_number(a[1], ptr + "/1"),
                         as_number(a[2], ptr + "/2"));
}

Eigen::Vector3d read_position(const json& v, const std::string& ptr) {
  const Eigen::Vector3d p = read_vec3(v, ptr);
  for (int k = 0; k < 3; ++k) {
    if (std::abs(p[k]) > kMaxCoordinateM)
      throw InvalidArgument(ptr + "/" + std::to_string(k), "must be within ±1000 m of the origin");
  }
  return p;
}

Eigen::Vector3d read_direction(const json& v, const std::string& ptr) {
  const Eigen::Vector3d d = read_vec3(v, ptr);
  const double scale = d.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) throw InvalidArgument(ptr, "must not be a zero vector");
  return (d / scale).normalized();
}

json write_vec3(const Eigen::Vector3d& v) {
  return json::array({finite_or_null(v.x()), finite_or_null(v.y()), finite_or_null(v.z())});
}

geometry::Pose read_pose(const json& v, const std::string& ptr) {
  reject_unknown_fields(v, {"position", "orientation"}, ptr);
  const Eigen::Vector3d p = read_position(require_field(v, "position", ptr), ptr + "/position");
  const std::string qptr = ptr + "/orientation";
  const auto& q = as_array(require_field(v, "orientation", ptr), qptr, 4);
  if (q.size() != 4) throw InvalidArgument(qptr, "must be an array [w, x, y, z]");
  auto quat =
      geometry::normalized_quaternion(as_number(q[0], qptr + "/0"), as_number(q[1], qptr + "/1"),
                                      as_number(q[2], qptr + "/2"), as_number(q[3], qptr + "/3"));
  if (!quat) throw InvalidArgument(qptr, "must not be a zero quaternion");
  return geometry::Pose(p, *quat);
}

json write_pose(const geometry::Pose& p) {
  const auto q = geometry::canonical(p.orientation);
  return {{"position", write_vec3(p.position)},
          {"orientation", json::array({finite_or_null(q.w()), finite_or_null(q.x()),
                                       finite_or_null(q.y()), finite_or_null(q.z())})}};
}

robot::RobotConfiguration read_robot_configuration(const json& v, const std::string& ptr) {
  reject_unknown_fields(v, {"x", "y", "theta", "pan", "tilt"}, ptr);
  robot::RobotConfiguration c;
  c.x = as_number(require_field(v, "x", ptr), ptr + "/x");
  c.y = as_number(require_field(v, "y", ptr), ptr + "/y");
  for (const auto& [value, name] : {std::pair{c.x, "/x"}, std::pair{c.y, "/y"}}) {
    if (std::abs(value) > kMaxCoordinateM)
      throw InvalidArgument(ptr + name, "must be within ±1000 m of the origin");
  }
  c.theta = as_number(require_field(v, "theta", ptr), ptr + "/theta");
  if (const auto* p = optional_field(v, "pan")) c.pan = as_number(*p, ptr + "/pan");
  if (const auto* t = optional_field(v, "tilt")) c.tilt = as_number(*t, ptr + "/tilt");
  return c;
}

json write_robot_configuration(const robot::RobotConfiguration& c) {
  return {{"x", c.x}, {"y", c.y}, {"theta", c.theta}, {"pan", c.pan}, {"tilt", c.tilt}};
}

}  // namespace asr::json_fields
