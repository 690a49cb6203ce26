#pragma once
// The simulated MILD (ALGORITHMS.md §11): kinematics from the robot model, a timing model for
// base and PTU moves and for detection, and fake detection of the environment's true object
// placements (all box corners inside a camera frustum and a line of sight facing the camera).
// Deterministic for a seed; simulated time only (it never sleeps).
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "engine/nbv/planner.hpp"
#include "engine/scene/environment.hpp"
#include "engine/scene/object_type.hpp"
#include "engine/search/robot_port.hpp"
#include "robot_adapters/sim/sensing.hpp"

namespace asr::robot_adapters {

struct SimOptions {
  robot::RobotDescription robot = robot::RobotDescription::mild();
  geometry::Frustum frustum;
  geometry::FrustumMode frustum_mode = geometry::FrustumMode::Union;  // sim.frustum_mode
  double base_speed_m_s = 0.35;
  double base_rot_speed_rad_s = 1.0;
  double ptu_speed_rad_s = 1.0;
  double detection_setup_s = 2.0;
  double normal_rating_min = 0.2;
  double normal_max_angle_rad = geometry::deg_to_rad(90.0);
  int occupancy_threshold = 40;  // a goal cell above this cost fails the move
  DetectorModel detector;        // how detection errs (sensing.hpp); perfect by default
  MotionModel motion;            // how moves err; exact by default
  std::uint64_t seed = 1;
};

// Why the base cannot stand at (x, y) on `cost_grid` — off the map, on an unknown cell, or on one
// whose cost is above `occupancy_threshold` (an obstacle or too near one) — or nothing when it
// can (anywhere without a grid). Moves and starts of the simulator are checked with it.
std::optional<std::string> standing_problem(const scene::CostGrid* cost_grid,
                                            int occupancy_threshold, double x, double y);

class SimRobot final : public search::RobotPort {
 public:
  // `types` gives boxes, lines of sight and detection times (types absent use the defaults);
  // `cost_grid` (optional) makes moves to occupied cells fail.
  SimRobot(std::vector<scene::ObjectPlacement> world,
           std::map<std::string, scene::ObjectTypeInfo> types, SimOptions options,
           const robot::RobotConfiguration& start, const scene::CostGrid* cost_grid = nullptr);

  search::RobotCapabilities capabilities() override;  // deterministic for its seed
  search::RobotState state() override;
  search::MoveResult move_to(const robot::RobotConfiguration& goal) override;
  search::DetectionResult detect(const std::vector<std::string>& types) override;

  // Robot time of a move from `from` to `to` (§11.1).
  double move_seconds(const robot::RobotConfiguration& from,
                      const robot::RobotConfiguration& to) const;
  // Whether the placement would be detected from the current configuration (no noise).
  bool visible(const scene::ObjectPlacement& object) const;
  // How well the current view sees it: the planner's utility u_a·u_d·u_n (0 outside the view).
  double view_utility(const scene::ObjectPlacement& object) const;

 private:
  std::vector<scene::ObjectPlacement> world_;
  std::map<std::string, scene::ObjectTypeInfo> types_;
  SimOptions options_;
  robot::RobotConfiguration current_;
  const scene::CostGrid* cost_grid_;
  scene::ObjectTypeInfo info_of(const std::string& type) const;
  // The detection of a visible object, with the detector's errors; nullopt when it is missed.
  std::optional<search::Detection> detect_one(const scene::ObjectPlacement& object);
  // A detection of one of `types` at a random place in the view, or nullopt (most calls).
  std::optional<search::Detection> false_positive(const std::vector<std::string>& types);
  std::mt19937_64 rng_;     // noise and misses: a fixed number of draws per visible object
  std::mt19937_64 errors_;  // invalid poses, false positives and motion: their own stream
};

}  // namespace asr::robot_adapters
