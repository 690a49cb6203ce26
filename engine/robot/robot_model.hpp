#pragma once
// The abstract robot / MILD (ALGORITHMS.md §7; seed §4.4): a base (x, y, θ) with a pan-tilt
// unit carrying a stereo camera. Forward kinematics to the view and camera poses, closed-form
// inverse kinematics choosing the configuration fastest to reach, and the movement inverse
// costs of the NBV rating (§6.5).
#include <optional>

#include "engine/geometry/pose.hpp"

namespace asr::robot {

struct RobotConfiguration {
  double x = 0.0, y = 0.0;  // base position, metres
  double theta = 0.0;       // base yaw, radians
  double pan = 0.0;         // PTU pan, radians (positive turns the head counter-clockwise)
  double tilt = 0.0;        // PTU tilt, radians (positive looks up)
};

// Numbers of the kinematic chain. `mild()` takes them from asr-ros mild.urdf and applies the
// simulated-head decisions of ALGORITHMS.md §7.2 (camera centre on the axis intersection).
struct RobotDescription {
  double pan_min_rad, pan_max_rad;  // planning limits
  double tilt_min_rad, tilt_max_rad;
  double head_height_m;                  // h: tilt-axis (camera) height
  double stereo_baseline_m;              // B
  double camera_forward_m, camera_up_m;  // (a, b): camera offset from the tilt axis
  Eigen::Vector2d pan_axis_offset_m;     // pan axis in the base frame
  double view_distance_m;                // d: distance to the view centre, (ncp + fcp)/2

  static RobotDescription mild();
  // Throws InvalidArgument naming the bad field (pointers under /robot_model).
  void validate() const;
};

// The view frame: origin at the stereo midpoint, +x the optical axis, y left, z up (§0.1).
geometry::Pose view_pose(const RobotDescription& r, const RobotConfiguration& c);
// Left camera at +B/2, right at −B/2 along the view y axis (view-frame orientation).
geometry::Pose left_camera_pose(const RobotDescription& r, const geometry::Pose& view);
geometry::Pose right_camera_pose(const RobotDescription& r, const geometry::Pose& view);
// Both, left first.
std::vector<geometry::Pose> camera_poses(const RobotDescription& r, const geometry::Pose& view);

// The configuration that looks at the view centre of `view` from distance d and is fastest
// to reach from `current` (pan/yaw redundancy solved exactly, §7.3). nullopt if the view is
// unreachable (tilt outside the limits).
std::optional<RobotConfiguration> inverse_kinematics(const RobotDescription& r,
                                                     const geometry::Pose& view,
                                                     const RobotConfiguration& current);

// The pan and tilt that point the view axis at `target` with the base where `base` stands (its
// x, y and θ kept): for a base that stopped off its goal, the head looks where the planned view
// looked. The camera's offsets from the axes are followed by fixed-point steps of the forward
// kinematics. nullopt if the angles lie outside the PTU's limits or the target is at the camera.
std::optional<RobotConfiguration> aim_head(const RobotDescription& r,
                                           const RobotConfiguration& base,
                                           const Eigen::Vector3d& target);

// The farthest (horizontally) the base position inverse_kinematics gives for a view at head
// height (the planner's views) can lie from the view's position, over every such view it can
// reach: the planner's bound on how far the base must drive to take a view at a given camera
// position. 1 mm for the MILD, whose camera sits on the axis intersection.
double max_base_distance_from_view(const RobotDescription& r);

struct InverseCosts {
  double base_translation = 0.0;  // i_B ∈ (0, 1]
  double base_rotation = 0.0;     // i_R ∈ [0, 1]
  double ptu = 0.0;               // P (weighted, ≤ min(ω_pan, ω_tilt))
  double recognition = 0.0;       // i_rec ∈ [0, 1], filled by the planner
};

// Turn-drive-turn rotation Θ from `from` to `to` (§6.5).
double base_rotation_angle(const RobotConfiguration& from, const RobotConfiguration& to);
// The movement terms of §6.5 (recognition left 0).
InverseCosts movement_costs(const RobotDescription& r, const RobotConfiguration& from,
                            const RobotConfiguration& to, double sigma_m, double w_pan,
                            double w_tilt);

}  // namespace asr::robot
