#pragma once
// JSON of the geometric values that the HTTP API and the robot protocol share: vectors, poses
// (quaternions [w, x, y, z], written with w ≥ 0) and robot configurations.
#include <string>

#include "codec/json_fields.hpp"
#include "engine/geometry/pose.hpp"
#include "engine/robot/robot_model.hpp"

namespace asr::json_fields {

// Positions and robot coordinates lie within geometry::kMaxCoordinateM of the origin.
using geometry::kMaxCoordinateM;

Eigen::Vector3d read_vec3(const json& v, const std::string& ptr);
// A position: each coordinate within ±kMaxCoordinateM.
Eigen::Vector3d read_position(const json& v, const std::string& ptr);
// A direction, returned as a unit vector (any finite non-zero length; scaled before normalizing
// so that [1e308, 1e308, 1e308] is the diagonal, not an overflow).
Eigen::Vector3d read_direction(const json& v, const std::string& ptr);
json write_vec3(const Eigen::Vector3d& v);
// {"position":[x,y,z],"orientation":[w,x,y,z]}; the quaternion is normalized, a zero or
// non-finite one is a 422.
geometry::Pose read_pose(const json& v, const std::string& ptr);
json write_pose(const geometry::Pose& p);

// {"x","y","theta","pan","tilt"} in metres and radians; pan and tilt default to 0.
robot::RobotConfiguration read_robot_configuration(const json& v, const std::string& ptr);
json write_robot_configuration(const robot::RobotConfiguration& c);

}  // namespace asr::json_fields
