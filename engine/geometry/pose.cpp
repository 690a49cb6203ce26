#include "engine/geometry/pose.hpp"

#include <cmath>
#include <limits>

namespace asr::geometry {

std::optional<Eigen::Quaterniond> normalized_quaternion(double w, double x, double y, double z) {
  if (!std::isfinite(w) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
    return std::nullopt;
  }
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (!(n >= kMinQuaternionNorm) || !std::isfinite(n)) return std::nullopt;
  return unit(Eigen::Quaterniond(w, x, y, z));
}

Eigen::Quaterniond unit(const Eigen::Quaterniond& q) {
  // Dividing a unit quaternion by its norm again can change the last bits; leaving it as it is
  // makes normalizing idempotent, so that a pose written to JSON and read back is the same.
  if (std::abs(q.squaredNorm() - 1.0) <= 8 * std::numeric_limits<double>::epsilon()) return q;
  return q.normalized();
}

Eigen::Quaterniond canonical(const Eigen::Quaterniond& q) {
  if (q.w() < 0.0) return Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z());
  return q;
}

Pose::Pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q)
    : position(p), orientation(unit(q)) {}

Pose Pose::compose(const Pose& other) const {
  return Pose(position + orientation * other.position, orientation * other.orientation);
}

Pose Pose::inverse() const {
  const Eigen::Quaterniond inv = orientation.conjugate();
  return Pose(-(inv * position), inv);
}

Eigen::Vector3d Pose::transform_point(const Eigen::Vector3d& v) const {
  return orientation * v + position;
}

bool Pose::is_approx(const Pose& other, double pos_tol, double rot_tol) const {
  return (position - other.position).norm() <= pos_tol &&
         angular_distance(orientation, other.orientation) <= rot_tol;
}

double angular_distance(const Eigen::Quaterniond& q1, const Eigen::Quaterniond& q2) {
  const Eigen::Quaterniond r = q1.conjugate() * q2;
  return 2.0 * std::atan2(r.vec().norm(), std::abs(r.w()));
}

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

Eigen::Quaterniond shortest_arc(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double d = a.dot(b);
  if (d > 1.0 - 1e-12) return Eigen::Quaterniond::Identity();
  if (d < -1.0 + 1e-12) {
    // π about an axis perpendicular to a: pick the cross product with the least aligned unit axis.
    Eigen::Vector3d axis = a.cross(Eigen::Vector3d::UnitX());
    if (axis.norm() < 1e-6) axis = a.cross(Eigen::Vector3d::UnitY());
    axis.normalize();
    return Eigen::Quaterniond(0.0, axis.x(), axis.y(), axis.z());
  }
  const Eigen::Vector3d c = a.cross(b);
  return Eigen::Quaterniond(1.0 + d, c.x(), c.y(), c.z()).normalized();
}

double wrap_angle(double a) {
  // fmod(a, 2π) is a itself for |a| < 2π (exactly): skipped there, where nearly every call lands
  // (std::fmod was an eighth of a session's compute, through the coverage search's sectors).
  double r = std::abs(a) < 2.0 * kPi ? a : std::fmod(a, 2.0 * kPi);  // (−2π, 2π)
  if (r <= -kPi) r += 2.0 * kPi;
  if (r > kPi) r -= 2.0 * kPi;
  return r;
}

double planar_angle_distance(double a, double b) {
  return std::abs(wrap_angle(a - b));
}

Eigen::Quaterniond from_euler_xyz_deg(double a_deg, double b_deg, double c_deg) {
  const Eigen::AngleAxisd rx(deg_to_rad(a_deg), Eigen::Vector3d::UnitX());
  const Eigen::AngleAxisd ry(deg_to_rad(b_deg), Eigen::Vector3d::UnitY());
  const Eigen::AngleAxisd rz(deg_to_rad(c_deg), Eigen::Vector3d::UnitZ());
  return Eigen::Quaterniond(rx * ry * rz).normalized();
}

}  // namespace asr::geometry
