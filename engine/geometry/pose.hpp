#pragma once
// Rigid poses and rotation helpers (ALGORITHMS.md §0.2). Hamilton quaternions, active
// rotations: v_W = R(q)·v + p. Every Pose holds a normalized quaternion.
#include <Eigen/Geometry>
#include <optional>

namespace asr::geometry {

constexpr double kPi = 3.14159265358979323846;
constexpr double kPoseEpsM = 1e-5;    // pose equality, positions (pose_eps_m)
constexpr double kPoseEpsRad = 1e-5;  // pose equality, rotations (pose_eps_rad)
constexpr double kMinQuaternionNorm = 1e-9;
// Every position the system handles lies within this many metres of the map origin (a
// building, not the solar system): larger finite numbers are refused instead of overflowing
// later (grid indices, distances, costs).
constexpr double kMaxCoordinateM = 1000.0;

inline double deg_to_rad(double deg) {
  return deg * kPi / 180.0;
}
inline double rad_to_deg(double rad) {
  return rad * 180.0 / kPi;
}

// Returns the normalized quaternion, or nullopt for a norm below 1e-9 or non-finite input.
std::optional<Eigen::Quaterniond> normalized_quaternion(double w, double x, double y, double z);
// q / |q|, or q itself when it is already of unit norm to within rounding (idempotent).
Eigen::Quaterniond unit(const Eigen::Quaterniond& q);

// q with w >= 0 (q and -q are the same rotation).
Eigen::Quaterniond canonical(const Eigen::Quaterniond& q);

struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  Pose() = default;
  // The quaternion is normalized here; callers validate user input before (a zero quaternion
  // is an InvalidArgument at the edge, see normalized_quaternion).
  Pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q);

  static Pose identity() { return Pose(); }

  // this · other: (p1 + R(q1) p2, q1 ⊗ q2).
  Pose compose(const Pose& other) const;
  Pose inverse() const;
  Eigen::Vector3d transform_point(const Eigen::Vector3d& v) const;
  // Positions within pos_tol metres and rotation within rot_tol radians (sign-invariant).
  bool is_approx(const Pose& other, double pos_tol = kPoseEpsM, double rot_tol = kPoseEpsRad) const;
};

// ang(q1, q2) = 2·atan2(|vec(r)|, |w(r)|), r = q1* ⊗ q2; in [0, π], sign-invariant.
double angular_distance(const Eigen::Quaterniond& q1, const Eigen::Quaterniond& q2);

// ∠(a, b) = atan2(|a×b|, a·b), in [0, π]; 0 if either vector is zero.
double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// Shortest-arc rotation taking unit vector a to unit vector b (identity / π-turn cases per §0.2).
Eigen::Quaterniond shortest_arc(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// wrap(α) in (−π, π] and δ(α, β) = |wrap(α − β)|.
double wrap_angle(double a);
double planar_angle_distance(double a, double b);

// World-file Euler angles in degrees: R = Rx(a)·Ry(b)·Rz(c).
Eigen::Quaterniond from_euler_xyz_deg(double a_deg, double b_deg, double c_deg);

}  // namespace asr::geometry
