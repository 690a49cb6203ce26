#include "engine/robot/robot_model.hpp"

#include <cmath>

#include "engine/common/check.hpp"

namespace asr::robot {

using geometry::deg_to_rad;
using geometry::planar_angle_distance;
using geometry::Pose;
using geometry::wrap_angle;

RobotDescription RobotDescription::mild() {
  RobotDescription r;
  // Planning limits (robot_model_services_settings_sim.yaml): pan −20…20°, tilt −45…25°.
  r.pan_min_rad = deg_to_rad(-20.0);
  r.pan_max_rad = deg_to_rad(20.0);
  r.tilt_min_rad = deg_to_rad(-45.0);
  r.tilt_max_rad = deg_to_rad(25.0);
  // mild.urdf: base → PTU base 1.425 m, pan → tilt 0.066 m, tilt → mount 0.039 m, cameras
  // 0.04 m along the mount; the recorded camera heights are ≈ 1.41 m. Decision §7.2: the
  // simulated head has its camera centre on the axis intersection at h = 1.41 m.
  r.head_height_m = 1.41;
  r.stereo_baseline_m = 0.153;  // left +0.081 m, right −0.072 m in the URDF
  r.camera_forward_m = 0.0;
  r.camera_up_m = 0.0;
  r.pan_axis_offset_m = Eigen::Vector2d::Zero();  // URDF: (0, −0.011)
  r.view_distance_m = 0.95;                       // (0.4 + 1.5) / 2
  return r;
}

void RobotDescription::validate() const {
  auto finite = [](double v) { return std::isfinite(v); };
  ASR_REQUIRE(finite(pan_min_rad) && finite(pan_max_rad) && pan_min_rad <= pan_max_rad,
              "/robot_model/pan_min_deg", "pan limits must be finite with min ≤ max");
  ASR_REQUIRE(finite(tilt_min_rad) && finite(tilt_max_rad) && tilt_min_rad <= tilt_max_rad,
              "/robot_model/tilt_min_deg", "tilt limits must be finite with min ≤ max");
  ASR_REQUIRE(tilt_min_rad >= -geometry::kPi / 2 && tilt_max_rad <= geometry::kPi / 2,
              "/robot_model/tilt_max_deg", "tilt limits must lie within ±90°");
  ASR_REQUIRE(finite(head_height_m) && head_height_m > 0, "/robot_model/head_height_m",
              "must be > 0");
  ASR_REQUIRE(finite(stereo_baseline_m) && stereo_baseline_m >= 0, "/robot_model/stereo_baseline_m",
              "must be ≥ 0");
  ASR_REQUIRE(finite(camera_forward_m) && finite(camera_up_m), "/robot_model/camera_offset_m",
              "must be finite");
  ASR_REQUIRE(pan_axis_offset_m.allFinite(), "/robot_model/pan_axis_offset_m", "must be finite");
  ASR_REQUIRE(finite(view_distance_m) && view_distance_m > 0, "/robot_model/view_distance_m",
              "must be > 0");
}

Pose view_pose(const RobotDescription& r, const RobotConfiguration& c) {
  const double psi = c.theta + c.pan;
  const Eigen::Vector2d t =
      Eigen::Vector2d(c.x, c.y) + Eigen::Rotation2Dd(c.theta) * r.pan_axis_offset_m;
  const double a = r.camera_forward_m, b = r.camera_up_m;
  const Eigen::Vector3d local(a * std::cos(c.tilt) - b * std::sin(c.tilt), 0.0,
                              a * std::sin(c.tilt) + b * std::cos(c.tilt));
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d p = Eigen::Vector3d(t.x(), t.y(), r.head_height_m) + yaw * local;
  return Pose(p, yaw * Eigen::Quaterniond(Eigen::AngleAxisd(-c.tilt, Eigen::Vector3d::UnitY())));
}

std::optional<RobotConfiguration> aim_head(const RobotDescription& r,
                                           const RobotConfiguration& base,
                                           const Eigen::Vector3d& target) {
  // The view axis has azimuth θ + pan and elevation tilt (view_pose); the camera moves with the
  // angles only by its offsets, so a few steps settle where it stands.
  RobotConfiguration c = base;
  for (int step = 0; step < 20; ++step) {
    const Eigen::Vector3d d = target - view_pose(r, c).position;
    const double horizontal = std::hypot(d.x(), d.y());
    if (horizontal < 1e-9 && std::abs(d.z()) < 1e-9) return std::nullopt;
    const double pan = geometry::wrap_angle(std::atan2(d.y(), d.x()) - c.theta);
    const double tilt = std::atan2(d.z(), horizontal);
    const bool settled =
        std::abs(geometry::wrap_angle(pan - c.pan)) < 1e-12 && std::abs(tilt - c.tilt) < 1e-12;
    c.pan = pan;
    c.tilt = tilt;
    if (settled) break;
  }
  if (c.pan < r.pan_min_rad || c.pan > r.pan_max_rad || c.tilt < r.tilt_min_rad ||
      c.tilt > r.tilt_max_rad)
    return std::nullopt;
  return c;
}

Pose left_camera_pose(const RobotDescription& r, const Pose& view) {
  return view.compose(
      Pose(Eigen::Vector3d(0, r.stereo_baseline_m / 2, 0), Eigen::Quaterniond::Identity()));
}

Pose right_camera_pose(const RobotDescription& r, const Pose& view) {
  return view.compose(
      Pose(Eigen::Vector3d(0, -r.stereo_baseline_m / 2, 0), Eigen::Quaterniond::Identity()));
}

std::vector<Pose> camera_poses(const RobotDescription& r, const Pose& view) {
  return {left_camera_pose(r, view), right_camera_pose(r, view)};
}

namespace {

// Tilt that makes the camera look at the view centre C from distance d (§7.3 steps 1–3).
struct HeadSolution {
  double tilt;
  Eigen::Vector2d tilt_axis_xy;
  double azimuth;
};

std::optional<HeadSolution> solve_head(const RobotDescription& r, const Pose& view) {
  const Eigen::Vector3d v = view.orientation * Eigen::Vector3d::UnitX();
  const double az = std::atan2(v.y(), v.x());
  const double d = r.view_distance_m;
  const Eigen::Vector3d C = view.position + d * v;
  const double a = r.camera_forward_m, b = r.camera_up_m;
  const double A = std::hypot(a + d, b);
  const double beta = std::atan2(b, a + d);
  const double s = (C.z() - r.head_height_m) / A;
  if (!(std::abs(s) <= 1.0)) return std::nullopt;
  const double tilt = std::asin(s) - beta;
  if (tilt < r.tilt_min_rad - 1e-12 || tilt > r.tilt_max_rad + 1e-12) return std::nullopt;
  const double l = A * std::cos(tilt + beta);
  const Eigen::Vector2d T = C.head<2>() - l * Eigen::Vector2d(std::cos(az), std::sin(az));
  return HeadSolution{std::clamp(tilt, r.tilt_min_rad, r.tilt_max_rad), T, az};
}

// The yaw in [lo, hi] (an arc, lo ≤ hi as real numbers) closest to `target`.
double closest_in_arc(double lo, double hi, double target) {
  const double mid = 0.5 * (lo + hi);
  const double offset = wrap_angle(target - mid);
  const double half = 0.5 * (hi - lo);
  if (std::abs(offset) <= half) return mid + offset;
  return offset > 0 ? hi : lo;
}

}  // namespace

std::optional<RobotConfiguration> inverse_kinematics(const RobotDescription& r, const Pose& view,
                                                     const RobotConfiguration& current) {
  const auto head = solve_head(r, view);
  if (!head) return std::nullopt;
  // Pan/yaw redundancy: the base yaw in [az − pan_max, az − pan_min] closest to the travel
  // heading minimises the turn-drive-turn rotation (§7.3 step 4).
  const Eigen::Vector2d from(current.x, current.y);
  const Eigen::Vector2d delta = head->tilt_axis_xy - from;
  const double eta = delta.norm() > 1e-3 ? std::atan2(delta.y(), delta.x()) : current.theta;
  const double theta =
      wrap_angle(closest_in_arc(head->azimuth - r.pan_max_rad, head->azimuth - r.pan_min_rad, eta));
  RobotConfiguration c;
  c.theta = theta;
  c.pan = std::clamp(wrap_angle(head->azimuth - theta), r.pan_min_rad, r.pan_max_rad);
  c.tilt = head->tilt;
  const Eigen::Vector2d base = head->tilt_axis_xy - Eigen::Rotation2Dd(theta) * r.pan_axis_offset_m;
  c.x = base.x();
  c.y = base.y();
  return c;
}

double max_base_distance_from_view(const RobotDescription& r) {
  // solve_head for a view at head height h, elevation e of its axis: the view centre lies
  // d·sin(e) above h, so A·sin(tilt + β) = d·sin(e), and the tilt axis T lies
  // d·cos(e) − A·cos(tilt + β) along the view's azimuth from the view position; the base is the
  // pan axis offset away from T. For a ≥ 0 that distance grows with |e|, so the extremes are at
  // the elevations of the tilt limits; sampled densely (with a margin) to hold for any (a, b).
  const double d = r.view_distance_m, a = r.camera_forward_m, b = r.camera_up_m;
  const double A = std::hypot(a + d, b), beta = std::atan2(b, a + d);
  const auto elevation = [&](double tilt) {
    return std::asin(std::clamp(A * std::sin(tilt + beta) / d, -1.0, 1.0));
  };
  const double lo = elevation(r.tilt_min_rad), hi = elevation(r.tilt_max_rad);
  double farthest = 0.0;
  constexpr int kSamples = 2000;
  for (int i = 0; i <= kSamples; ++i) {
    const double e = lo + (hi - lo) * i / kSamples;
    const double s = d * std::sin(e);
    const double l = std::sqrt(std::max(0.0, A * A - s * s));
    farthest = std::max(farthest, std::abs(d * std::cos(e) - l));
  }
  return farthest + 1e-3 + r.pan_axis_offset_m.norm();
}

double base_rotation_angle(const RobotConfiguration& from, const RobotConfiguration& to) {
  const double D = std::hypot(to.x - from.x, to.y - from.y);
  if (D < 1e-3) return planar_angle_distance(from.theta, to.theta);
  const double eta = std::atan2(to.y - from.y, to.x - from.x);
  return planar_angle_distance(from.theta, eta) + planar_angle_distance(eta, to.theta);
}

InverseCosts movement_costs(const RobotDescription& r, const RobotConfiguration& from,
                            const RobotConfiguration& to, double sigma_m, double w_pan,
                            double w_tilt) {
  InverseCosts c;
  const double D = std::hypot(to.x - from.x, to.y - from.y);
  c.base_translation = std::exp(-D * D / (2.0 * sigma_m * sigma_m));
  c.base_rotation = 1.0 - base_rotation_angle(from, to) / (2.0 * geometry::kPi);
  const double pan_range = r.pan_max_rad - r.pan_min_rad;
  const double tilt_range = r.tilt_max_rad - r.tilt_min_rad;
  const double pan_term =
      pan_range > 0 ? w_pan * (1.0 - std::abs(to.pan - from.pan) / pan_range) : w_pan;
  const double tilt_term =
      tilt_range > 0 ? w_tilt * (1.0 - std::abs(to.tilt - from.tilt) / tilt_range) : w_tilt;
  c.ptu = std::max(0.0, std::min(pan_term, tilt_term));
  return c;
}

}  // namespace asr::robot
