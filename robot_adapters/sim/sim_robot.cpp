#include "robot_adapters/sim/sim_robot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <set>

#include "engine/geometry/kernel.hpp"
#include "engine/nbv/view_rating.hpp"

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
      rng_(options.seed),
      errors_(options.seed * 0x9E3779B97F4A7C15ull + 0x5EED) {
  validate(options_.detector, "/detector");
  validate(options_.motion, "/motion");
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
  c.exact_detector = options_.detector.exact();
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

std::optional<std::string> standing_problem(const scene::CostGrid* cost_grid,
                                            int occupancy_threshold, double x, double y) {
  if (!cost_grid) return std::nullopt;
  const auto m = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    return std::string(buf);
  };
  const std::string at = "(" + m(x) + ", " + m(y) + ")";
  if (x < cost_grid->min_x() || x >= cost_grid->max_x() || y < cost_grid->min_y() ||
      y >= cost_grid->max_y()) {
    return at + " is off the map (x " + m(cost_grid->min_x()) + " to " + m(cost_grid->max_x()) +
           " m, y " + m(cost_grid->min_y()) + " to " + m(cost_grid->max_y()) + " m)";
  }
  const int v = cost_grid->value_at(x, y);
  if (v < 0) return at + " is on an unknown cell of the map";
  if (v > occupancy_threshold)
    return at + " is in or too near an obstacle (cost " + std::to_string(v) + " above " +
           std::to_string(occupancy_threshold) + ")";
  return std::nullopt;
}

search::MoveResult SimRobot::move_to(const robot::RobotConfiguration& goal) {
  search::MoveResult r;
  if (standing_problem(cost_grid_, options_.occupancy_threshold, goal.x, goal.y)) {
    r.reached = false;
    r.configuration = current_;
    r.error = "goal cell is occupied or unknown";
    return r;
  }
  robot::RobotConfiguration target = goal;
  target.pan = std::clamp(goal.pan, options_.robot.pan_min_rad, options_.robot.pan_max_rad);
  target.tilt = std::clamp(goal.tilt, options_.robot.tilt_min_rad, options_.robot.tilt_max_rad);
  r.seconds = move_seconds(current_, target);
  // Where the base and the PTU really stop (a navigation stack ends near its goal).
  const auto& m = options_.motion;
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double ex = gauss(errors_), ey = gauss(errors_), et = gauss(errors_);
  const double ep = gauss(errors_), el = gauss(errors_);
  // A base that is not asked to move stays where it is (only the head turns).
  const bool base_moves = std::hypot(goal.x - current_.x, goal.y - current_.y) > 1e-6 ||
                          std::abs(geometry::wrap_angle(goal.theta - current_.theta)) > 1e-9;
  if (base_moves) {
    target.x += m.base_position_noise_m * ex;
    target.y += m.base_position_noise_m * ey;
    target.theta = geometry::wrap_angle(target.theta + m.base_orientation_noise_rad * et);
  }
  target.pan = std::clamp(target.pan + m.ptu_noise_rad * ep, options_.robot.pan_min_rad,
                          options_.robot.pan_max_rad);
  target.tilt = std::clamp(target.tilt + m.ptu_noise_rad * el, options_.robot.tilt_min_rad,
                           options_.robot.tilt_max_rad);
  current_ = target;
  r.reached = true;
  r.configuration = current_;
  return r;
}

scene::ObjectTypeInfo SimRobot::info_of(const std::string& type) const {
  const auto it = types_.find(type);
  return it != types_.end()
             ? it->second
             : scene::ObjectTypeInfo{type, {}, {}, scene::kDefaultDetectionSeconds, "", false};
}

bool SimRobot::visible(const scene::ObjectPlacement& object) const {
  const Pose view = robot::view_pose(options_.robot, current_);
  const scene::ObjectTypeInfo info = info_of(object.type);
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

double SimRobot::view_utility(const scene::ObjectPlacement& object) const {
  nbv::NbvParameters p;
  p.frustum = options_.frustum;
  p.frustum_mode = options_.frustum_mode;
  p.normal_angle_rad = options_.normal_max_angle_rad;
  const auto prediction =
      nbv::make_prediction(object.type, object.instance_id, object.pose,
                           info_of(object.type).effective_lines_of_sight(), nullptr);
  return nbv::utility(nbv::view_geometry(robot::view_pose(options_.robot, current_), p), prediction,
                      p);
}

std::optional<search::Detection> SimRobot::detect_one(const scene::ObjectPlacement& object) {
  const DetectorModel& m = options_.detector;
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  // A fixed number of draws per visible object whatever the settings: errors are reproducible.
  const double miss = uniform(rng_);
  const Eigen::Vector3d dp(gauss(rng_), gauss(rng_), gauss(rng_));
  const Eigen::Vector3d dr(gauss(rng_), gauss(rng_), gauss(rng_));
  const double p_miss =
      m.miss_probability +
      (m.edge_miss_probability > 0 ? m.edge_miss_probability * (1.0 - view_utility(object)) : 0.0);
  if (miss < p_miss) return std::nullopt;
  if (const auto r = m.range_m.find(object.type); r != m.range_m.end()) {
    const Pose view = robot::view_pose(options_.robot, current_);
    if ((object.pose.position - view.position).norm() > r->second) return std::nullopt;
  }
  search::Detection d;
  d.type = object.type;
  d.instance_id = object.instance_id;
  d.pose = object.pose;
  d.pose.position += m.position_noise_m * dp;
  const double s = m.orientation_noise_rad;
  const Eigen::Quaterniond qx(Eigen::AngleAxisd(s * dr.x(), Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond qy(Eigen::AngleAxisd(s * dr.y(), Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond qz(Eigen::AngleAxisd(s * dr.z(), Eigen::Vector3d::UnitZ()));
  d.pose.orientation = (qx * qy * qz * d.pose.orientation).normalized();
  if (m.invalid_pose_probability > 0 && uniform(errors_) < m.invalid_pose_probability) {
    // An invalid pose: any orientation, the position up to 0.2 m off.
    const Eigen::Vector4d q(gauss(errors_), gauss(errors_), gauss(errors_), gauss(errors_));
    const Eigen::Vector3d off(gauss(errors_), gauss(errors_), gauss(errors_));
    d.pose.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
    d.pose.position += off.normalized() * 0.2 * uniform(errors_);
  }
  return d;
}

std::optional<search::Detection> SimRobot::false_positive(const std::vector<std::string>& types) {
  const DetectorModel& m = options_.detector;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  if (!(m.false_positive_rate > 0) || types.empty() || uniform(errors_) >= m.false_positive_rate)
    return std::nullopt;
  // A searched type, an id the world holds for it (a known key), at a random place in the view.
  const std::string& type =
      types[static_cast<std::size_t>(uniform(errors_) * types.size()) % types.size()];
  std::vector<const scene::ObjectPlacement*> of_type;
  for (const auto& o : world_)
    if (o.type == type) of_type.push_back(&o);
  const auto& f = options_.frustum;
  const double depth = f.ncp_m + (f.fcp_m - f.ncp_m) * uniform(errors_);
  const double ax = (uniform(errors_) - 0.5) * f.fovx_rad,
               ay = (uniform(errors_) - 0.5) * f.fovy_rad;
  const double yaw = (uniform(errors_) - 0.5) * 2 * geometry::kPi;
  const Pose view = robot::view_pose(options_.robot, current_);
  search::Detection d;
  d.type = type;
  d.instance_id =
      of_type.empty()
          ? ""
          : of_type[static_cast<std::size_t>(uniform(errors_) * of_type.size()) % of_type.size()]
                ->instance_id;
  d.pose.position =
      view.transform_point(Eigen::Vector3d(depth, depth * std::tan(ax), depth * std::tan(ay)));
  d.pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  return d;
}

search::DetectionResult SimRobot::detect(const std::vector<std::string>& types) {
  search::DetectionResult out;
  const std::set<std::string> searched(types.begin(), types.end());
  out.seconds = options_.detection_setup_s;
  for (const auto& t : searched) out.seconds += info_of(t).detection_seconds;
  for (const auto& object : world_) {
    if (!searched.count(object.type) || !visible(object)) continue;
    if (auto d = detect_one(object)) out.objects.push_back(std::move(*d));
  }
  if (auto fp = false_positive({searched.begin(), searched.end()})) out.objects.push_back(*fp);
  return out;
}

}  // namespace asr::robot_adapters
