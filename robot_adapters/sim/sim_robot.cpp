#include "robot_adapters/sim/sim_robot.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include "engine/geometry/kernel.hpp"

namespace asr::robot_adapters {

using geometry::planar_angle_distance;
using geometry::Pose;

SimRobot::SimRobot(std::vector<scene::ObjectPlacement> world,
                   std::map<std::string, scene::ObjectTypeInfo> types, SimOptions options,
                   const robot::RobotConfiguration& start, const scene::CostGrid* cost_grid)
    : world_(std::move(world)),
      types_(std::move(types)),
      options_(options),
      current_(start),
      cost_grid_(cost_grid),
      rng_(options.seed) {
  // Instances in a fixed order: (type, id, index) — the simulator's PRNG follows it.
  std::stable_sort(world_.begin(), world_.end(), [](const auto& a, const auto& b) {
    if (a.type != b.type) return a.type < b.type;
    return a.instance_id < b.instance_id;
  });
}

search::RobotCapabilities SimRobot::capabilities() {
  search::RobotCapabilities c;
  c.name = "sim-mild";
  c.robot = options_.robot;
  c.frustum = options_.frustum;
  c.base_speed_m_s = options_.base_speed_m_s;
  c.base_rot_speed_rad_s = options_.base_rot_speed_rad_s;
  c.ptu_speed_rad_s = options_.ptu_speed_rad_s;
  std::set<std::string> types;
  for (const auto& o : world_) types.insert(o.type);
  c.detectable_types.assign(types.begin(), types.end());
  c.deterministic = true;
  return c;
}

search::RobotState SimRobot::state() {
  return {current_, robot::view_pose(options_.robot, current_)};
}

double SimRobot::move_seconds(const robot::RobotConfiguration& from,
                              const robot::RobotConfiguration& to) const {
  const double D = std::hypot(to.x - from.x, to.y - from.y);
  const double w = options_.base_rot_speed_rad_s;
  double base;
  if (D >= 1e-3) {
    const double eta = std::atan2(to.y - from.y, to.x - from.x);
    base = planar_angle_distance(from.theta, eta) / w + D / options_.base_speed_m_s +
           planar_angle_distance(eta, to.theta) / w;
  } else {
    base = planar_angle_distance(from.theta, to.theta) / w;
  }
  const double ptu = std::max(std::abs(to.pan - from.pan), std::abs(to.tilt - from.tilt)) /
                     options_.ptu_speed_rad_s;
  return std::max(base, ptu);
}

search::MoveResult SimRobot::move_to(const robot::RobotConfiguration& goal) {
  search::MoveResult r;
  if (cost_grid_) {
    const int v = cost_grid_->value_at(goal.x, goal.y);
    if (v < 0 || v > options_.occupancy_threshold) {
      r.reached = false;
      r.configuration = current_;
      r.error = "goal cell is occupied or unknown";
      return r;
    }
  }
  robot::RobotConfiguration target = goal;
  target.pan = std::clamp(goal.pan, options_.robot.pan_min_rad, options_.robot.pan_max_rad);
  target.tilt = std::clamp(goal.tilt, options_.robot.tilt_min_rad, options_.robot.tilt_max_rad);
  r.seconds = move_seconds(current_, target);
  current_ = target;
  r.reached = true;
  r.configuration = current_;
  return r;
}

bool SimRobot::visible(const scene::ObjectPlacement& object) const {
  const Pose view = robot::view_pose(options_.robot, current_);
  const auto it = types_.find(object.type);
  const scene::ObjectTypeInfo info =
      it != types_.end() ? it->second : scene::ObjectTypeInfo{object.type, {}, {}, 3.0, "", false};
  const auto corners = info.effective_bounding_box();
  const auto lines = info.effective_lines_of_sight();
  auto passes = [&](const Pose& camera) {
    const Pose camera_inv = camera.inverse();
    for (const auto& c : corners) {
      if (!options_.frustum.contains(camera_inv.transform_point(object.pose.transform_point(c))))
        return false;
    }
    if (lines.empty()) return true;
    const Eigen::Vector3d to_camera = camera.position - object.pose.position;
    double best = 0.0;
    for (const auto& n : lines) {
      best = std::max(
          best, geometry::kernel(geometry::angle_between(object.pose.orientation * n, to_camera),
                                 options_.normal_max_angle_rad));
    }
    return best > options_.normal_rating_min;
  };
  return geometry::seen_by(options_.frustum_mode,
                           passes(robot::left_camera_pose(options_.robot, view)),
                           passes(robot::right_camera_pose(options_.robot, view)));
}

search::DetectionResult SimRobot::detect(const std::vector<std::string>& types) {
  search::DetectionResult out;
  const std::set<std::string> searched(types.begin(), types.end());
  out.seconds = options_.detection_setup_s;
  for (const auto& t : searched) {
    const auto it = types_.find(t);
    out.seconds +=
        it != types_.end() ? it->second.detection_seconds : scene::kDefaultDetectionSeconds;
  }
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (const auto& object : world_) {
    if (!searched.count(object.type) || !visible(object)) continue;
    search::Detection d;
    d.type = object.type;
    d.instance_id = object.instance_id;
    d.pose = object.pose;
    // The PRNG is consumed in a fixed order whatever the options, so noise is reproducible.
    const double drop = uniform(rng_);
    const Eigen::Vector3d dp(gauss(rng_), gauss(rng_), gauss(rng_));
    const Eigen::Vector3d dr(gauss(rng_), gauss(rng_), gauss(rng_));
    if (drop < options_.dropout) continue;
    d.pose.position += options_.pos_noise_m * dp;
    const double s = options_.rot_noise_rad;
    const Eigen::Quaterniond qx(Eigen::AngleAxisd(s * dr.x(), Eigen::Vector3d::UnitX()));
    const Eigen::Quaterniond qy(Eigen::AngleAxisd(s * dr.y(), Eigen::Vector3d::UnitY()));
    const Eigen::Quaterniond qz(Eigen::AngleAxisd(s * dr.z(), Eigen::Vector3d::UnitZ()));
    d.pose.orientation = (qx * qy * qz * d.pose.orientation).normalized();
    out.objects.push_back(std::move(d));
  }
  return out;
}

}  // namespace asr::robot_adapters
