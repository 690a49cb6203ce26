#pragma once
// Next-best-view estimation (ALGORITHMS.md §6; seed §4.6, Algorithms 22–25): candidate views on
// a hexagonal grid of camera positions × golden-angle spiral orientations, rated by the
// utility of the predicted object poses they see against the inverse costs of reaching them,
// refined iteratively around the best; the object set to search is chosen exactly per view.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "engine/common/enum_names.hpp"
#include "engine/common/executor.hpp"
#include "engine/geometry/frustum.hpp"
#include "engine/geometry/pose.hpp"
#include "engine/robot/robot_model.hpp"
#include "engine/scene/cost_grid.hpp"
#include "engine/scene/environment.hpp"
#include "engine/scene/object_type.hpp"

namespace asr::nbv {

using geometry::Frustum;
using geometry::FrustumMode;
using geometry::FrustumPlanes;
using geometry::seen_by;

// A predicted object pose with its lines of sight (world frame) and their active flags.
struct NbvPrediction {
  std::string type;
  std::string instance_id;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> lines;  // unit, world frame
  std::vector<char> active;            // one flag per line
  // Ours: the object's bounding box at the predicted pose (world frame): its centre's offset
  // from `position` and its half-edge vectors. A view counts the prediction as inside its
  // frustum only if the whole box is (what the detector needs to see it); zero = a point, the
  // seed's test.
  Eigen::Vector3d box_offset = Eigen::Vector3d::Zero();
  Eigen::Matrix3d box_half_axes = Eigen::Matrix3d::Zero();
};

// A prediction of `type` at `pose`, with the type's lines of sight (object frame) and bounding
// box (object frame; nullptr = a point) turned into the world frame, all lines active.
NbvPrediction make_prediction(const std::string& type, const std::string& instance_id,
                              const geometry::Pose& pose,
                              const std::vector<Eigen::Vector3d>& lines_object_frame,
                              const scene::OrientedBox* box_object_frame);

struct UsedView {
  geometry::Pose view;
  std::vector<std::string> object_types;
};

// The smallest first hexagon radius a request may ask for (the planner's work grows with 1/r²).
constexpr double kMinHexRadiusM = 0.01;

struct NbvParameters {
  Frustum frustum;
  FrustumMode frustum_mode = FrustumMode::Intersection;
  double normal_angle_rad = geometry::deg_to_rad(45.0);  // u_n threshold
  double update_angle_rad = geometry::deg_to_rad(45.0);  // invalidation threshold
  double w_utility = 60, w_base = 135, w_pan = 1, w_tilt = 1, w_rot = 10, w_recog = 10;
  double sigma_m = 2.0;
  double hex_radius_m = 0.15;
  double min_hex_radius_m = 0.01;
  int orientation_samples = 384;
  double rating_epsilon = 0.01;
  int max_iterations = 20;
  int occupancy_threshold = 40;
  double min_utility = 0.1;
  double deactivated_ratio_remove = 0.8;
  double robot_radius_m = 0.38, inflation_m = 0.65;
  robot::RobotDescription robot = robot::RobotDescription::mild();
  std::map<std::string, double> detection_seconds;  // τ_t per type (default 3 s)

  // The half angle of the u_a cone: a prediction farther than it off the view axis has u_a = 0.
  double ua_cone_rad() const { return std::min(frustum.fovx_rad, frustum.fovy_rad) / 2; }
  double normalizer() const {
    return w_utility + w_base + std::min(w_pan, w_tilt) + w_rot + w_recog;
  }
  void validate() const;  // InvalidArgument naming the field (pointers under /parameters)
};

struct NbvRequest {
  std::vector<NbvPrediction> predictions;
  robot::RobotConfiguration current;
  const scene::CostGrid* cost_grid = nullptr;  // optional
  std::vector<UsedView> used_views;
  NbvParameters parameters;
  // Views rated in every step besides the grid (benchmarks compare a given view this way).
  std::vector<geometry::Pose> extra_views;
  std::stop_token stop;  // plan() throws Cancelled once it is requested
  // Rate every candidate position of every step (the baseline of tests and benchmarks); by
  // default positions whose bounds cannot win are skipped, with the same result.
  bool exhaustive = false;
  // Where the candidate positions are rated (inline when null); the result does not depend on it.
  Executor* executor = nullptr;
};

// How a planning call ended. Found is the only status with a view; every other says why none.
enum class NbvStatus {
  Found,
  NoActivePredictions,            // every prediction's lines of sight are deactivated
  NoOrientationWithinTiltLimits,  // no sampled orientation fits the PTU's tilt range
  PredictionsOutsideMap,          // no free cell of the map near the predictions
  NoViewWithUtility,              // no position sees a prediction
  NoReachableView,                // views with utility, none of them reachable
  UtilityBelowMinimum,            // the best view's utility is below min_utility
};
inline constexpr EnumNames<NbvStatus, 7> kNbvStatusNames{{{
    {NbvStatus::Found, "found"},
    {NbvStatus::NoActivePredictions, "no_active_predictions"},
    {NbvStatus::NoOrientationWithinTiltLimits, "no_orientation_within_tilt_limits"},
    {NbvStatus::PredictionsOutsideMap, "predictions_outside_map"},
    {NbvStatus::NoViewWithUtility, "no_view_with_utility"},
    {NbvStatus::NoReachableView, "no_reachable_view"},
    {NbvStatus::UtilityBelowMinimum, "utility_below_minimum"},
}}};

struct NbvResult {
  NbvStatus status = NbvStatus::NoViewWithUtility;
  bool found() const { return status == NbvStatus::Found; }
  geometry::Pose view;
  robot::RobotConfiguration configuration;
  std::vector<std::string> object_types;  // S*
  double utility = 0.0;                   // U(S*, V*), unnormalised
  double utility_max = 0.0;               // U_max of the last step
  double rating = 0.0;                    // r ∈ [0, 1]
  robot::InverseCosts costs;
  int iterations = 0;
  std::size_t candidates_evaluated = 0;  // views rated: positions rated × orientations
  std::size_t predictions_used = 0;      // after the prefilter
  std::vector<double> extra_ratings;     // r of each extra view in the last step (0 if unrated)
};

NbvResult plan(const NbvRequest& request);

// Deactivates the active lines of the predictions of `types` inside `view`'s frustum that point
// towards the camera within the update angle (§6.10). Returns the number deactivated.
int invalidate(std::vector<NbvPrediction>& predictions, const geometry::Pose& view,
               const std::vector<std::string>& types, const NbvParameters& params);

// Drops every prediction with at least `ratio` of its lines of sight deactivated (or none at
// all): an object hypothesis nobody can confirm any more (§6.2, nbv.deactivated_ratio_remove).
std::vector<NbvPrediction> remove_invalidated(std::vector<NbvPrediction> predictions, double ratio);

// Exact object-set choice (§6.7) for one view: per-type utilities U_t (types in `types` order,
// sorted by name), their detection times, U_max and the movement part M of the reward
// numerator. Returns the chosen indices and the reward r; empty if no type has U_t > 0.
struct SubsetChoice {
  std::vector<std::size_t> chosen;
  double rating = 0.0;
};
SubsetChoice choose_object_set(const std::vector<std::string>& types,
                               const std::vector<double>& utility,
                               const std::vector<double>& detection_seconds, double u_max,
                               double movement, const NbvParameters& params);
// Brute-force reference: every non-empty subset with U(S) > 0.
SubsetChoice choose_object_set_brute_force(const std::vector<std::string>& types,
                                           const std::vector<double>& utility,
                                           const std::vector<double>& detection_seconds,
                                           double u_max, double movement,
                                           const NbvParameters& params);

}  // namespace asr::nbv
