#include "engine/nbv/planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <thread>
#include <unordered_map>

#include "engine/common/check.hpp"
#include "engine/geometry/kernel.hpp"

namespace asr::nbv {

using geometry::angle_between;
using geometry::kernel;
using geometry::kPi;
using geometry::Pose;

void NbvParameters::validate() const {
  auto finite = [](double v) { return std::isfinite(v); };
  ASR_REQUIRE(finite(frustum.fovx_rad) && frustum.fovx_rad > 0 && frustum.fovx_rad < kPi,
              "/parameters/fovx_deg", "must be in (0, 180)");
  ASR_REQUIRE(finite(frustum.fovy_rad) && frustum.fovy_rad > 0 && frustum.fovy_rad < kPi,
              "/parameters/fovy_deg", "must be in (0, 180)");
  ASR_REQUIRE(finite(frustum.ncp_m) && frustum.ncp_m >= 0, "/parameters/ncp_m", "must be ≥ 0");
  ASR_REQUIRE(finite(frustum.fcp_m) && frustum.fcp_m > frustum.ncp_m, "/parameters/fcp_m",
              "must be > ncp_m");
  ASR_REQUIRE(finite(normal_angle_rad) && normal_angle_rad > 0, "/parameters/normal_angle_deg",
              "must be > 0");
  ASR_REQUIRE(finite(update_angle_rad) && update_angle_rad > 0, "/parameters/update_angle_deg",
              "must be > 0");
  for (auto [w, name] : {std::pair{w_utility, "w_utility"},
                         {w_base, "w_base"},
                         {w_pan, "w_pan"},
                         {w_tilt, "w_tilt"},
                         {w_rot, "w_rot"},
                         {w_recog, "w_recog"}}) {
    ASR_REQUIRE(finite(w) && w >= 0, std::string("/parameters/") + name,
                "must be a finite weight ≥ 0");
  }
  ASR_REQUIRE(normalizer() > 0, "/parameters/w_utility", "the weights must not all be 0");
  ASR_REQUIRE(finite(sigma_m) && sigma_m > 0, "/parameters/sigma_m", "must be > 0");
  // Bounds on the work: the candidate positions grow with (extent / radius)².
  ASR_REQUIRE(finite(hex_radius_m) && hex_radius_m >= kMinHexRadiusM && hex_radius_m <= 5,
              "/parameters/hex_radius_m", "must be in 0.01…5 m");
  ASR_REQUIRE(finite(min_hex_radius_m) && min_hex_radius_m >= kMinHexRadiusM / 10 &&
                  min_hex_radius_m <= hex_radius_m,
              "/parameters/min_hex_radius_m", "must be in 0.001 m…hex_radius_m");
  ASR_REQUIRE(orientation_samples >= 1 && orientation_samples <= 100000,
              "/parameters/orientation_samples", "must be in 1…100000");
  ASR_REQUIRE(finite(rating_epsilon) && rating_epsilon >= 0, "/parameters/rating_epsilon",
              "must be ≥ 0");
  ASR_REQUIRE(max_iterations >= 1 && max_iterations <= 100, "/parameters/max_iterations",
              "must be in 1…100");
  ASR_REQUIRE(occupancy_threshold >= 0 && occupancy_threshold <= 100,
              "/parameters/occupancy_threshold", "must be in 0…100");
  ASR_REQUIRE(finite(min_utility) && min_utility >= 0, "/parameters/min_utility", "must be ≥ 0");
  ASR_REQUIRE(finite(deactivated_ratio_remove) && deactivated_ratio_remove > 0 &&
                  deactivated_ratio_remove <= 1,
              "/parameters/deactivated_ratio_remove", "must be in (0, 1]");
  ASR_REQUIRE(finite(robot_radius_m) && robot_radius_m >= 0 && finite(inflation_m) &&
                  inflation_m >= robot_radius_m,
              "/parameters/inflation_m", "must be ≥ robot_radius_m ≥ 0");
  for (const auto& [type, t] : detection_seconds) {
    ASR_REQUIRE(finite(t) && t > 0, "/parameters/detection_seconds/" + type, "must be > 0");
  }
  robot.validate();
}

// ---- cost grid ----

namespace {

// 1-D squared Euclidean distance transform (Felzenszwalb & Huttenlocher).
void edt_1d(const std::vector<double>& f, std::vector<double>& d, std::vector<int>& v,
            std::vector<double>& z) {
  const int n = static_cast<int>(f.size());
  const double inf = std::numeric_limits<double>::infinity();
  int k = 0;
  v[0] = 0;
  z[0] = -inf;
  z[1] = inf;
  for (int q = 1; q < n; ++q) {
    if (f[q] == inf) continue;
    if (f[v[k]] == inf) {
      v[k] = q;
      continue;
    }
    double s;
    for (;;) {
      s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k]);
      if (s > z[k] || k == 0) break;
      --k;
    }
    if (s <= z[k] && k == 0) {
      v[0] = q;
      z[0] = -inf;
      z[1] = inf;
      continue;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = inf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    d[q] = f[v[k]] == inf ? inf : (q - v[k]) * (q - v[k]) + f[v[k]];
  }
}

}  // namespace

CostGrid::CostGrid(const scene::OccupancyGrid& occupancy, int obstacle_threshold,
                   double robot_radius_m, double inflation_m)
    : occupancy_(occupancy), grid_(occupancy) {
  const int w = grid_.width, h = grid_.height;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(static_cast<std::size_t>(w) * h, inf);
  for (std::size_t i = 0; i < dist.size(); ++i) {
    if (occupancy.cells[i] > obstacle_threshold) dist[i] = 0.0;
  }
  const int n = std::max(w, h);
  std::vector<double> f(static_cast<std::size_t>(n)), d(static_cast<std::size_t>(n)),
      z(static_cast<std::size_t>(n) + 1);
  std::vector<int> v(static_cast<std::size_t>(n));
  for (int x = 0; x < w; ++x) {
    f.resize(h);
    d.resize(h);
    for (int y = 0; y < h; ++y) f[y] = dist[static_cast<std::size_t>(y) * w + x];
    edt_1d(f, d, v, z);
    for (int y = 0; y < h; ++y) dist[static_cast<std::size_t>(y) * w + x] = d[y];
  }
  for (int y = 0; y < h; ++y) {
    f.resize(w);
    d.resize(w);
    for (int x = 0; x < w; ++x) f[x] = dist[static_cast<std::size_t>(y) * w + x];
    edt_1d(f, d, v, z);
    for (int x = 0; x < w; ++x) dist[static_cast<std::size_t>(y) * w + x] = d[x];
  }
  for (std::size_t i = 0; i < dist.size(); ++i) {
    const int original = occupancy.cells[i];
    if (original < 0) {
      grid_.cells[i] = -1;
      continue;
    }
    const double meters = std::sqrt(dist[i]) * grid_.resolution_m;
    if (original > obstacle_threshold || meters <= robot_radius_m) {
      grid_.cells[i] = 100;
    } else if (meters < inflation_m) {
      const double t = (meters - robot_radius_m) / std::max(1e-12, inflation_m - robot_radius_m);
      grid_.cells[i] = static_cast<std::int8_t>(std::clamp(std::lround(99.0 - 98.0 * t), 1L, 99L));
    } else {
      grid_.cells[i] = 0;
    }
  }
}

int CostGrid::value_at(double x, double y) const {
  const auto v = grid_.value_at(x, y);
  return v ? *v : -1;
}

int CostGrid::occupancy_at(double x, double y) const {
  const auto v = occupancy_.value_at(x, y);
  return v ? *v : -1;
}

// ---- geometry of views ----

namespace {

struct ViewGeometry {
  Eigen::Vector3d centre;
  Eigen::Matrix3d R;  // view → world
  Eigen::Vector3d axis;
  Eigen::Vector3d left, right;  // camera centres
};

ViewGeometry view_geometry(const Pose& view, double baseline) {
  ViewGeometry g;
  g.centre = view.position;
  g.R = view.orientation.toRotationMatrix();
  g.axis = g.R.col(0);
  g.left = g.centre + g.R.col(1) * (baseline / 2);
  g.right = g.centre - g.R.col(1) * (baseline / 2);
  return g;
}

// The prediction (its whole box) inside the frusta the mode asks for.
bool in_view(const ViewGeometry& g, const NbvPrediction& pr, const NbvParameters& p) {
  const FrustumPlanes planes(p.frustum);
  const Eigen::Vector3d centre = pr.position + pr.box_offset;
  const Eigen::Matrix3d box = g.R.transpose() * pr.box_half_axes;
  auto inside = [&](const Eigen::Vector3d& camera) {
    return planes.room(g.R.transpose() * (centre - camera), box) >= 0;
  };
  return seen_by(p.frustum_mode, inside(g.left), inside(g.right));
}

// u = u_a·u_d·u_n of one prediction for one view (§6.4); 0 outside the frustum.
double utility(const ViewGeometry& g, const NbvPrediction& pr, const NbvParameters& p) {
  const Eigen::Vector3d d = pr.position - g.centre;
  const double ua =
      kernel(angle_between(g.axis, d), std::min(p.frustum.fovx_rad, p.frustum.fovy_rad) / 2);
  if (ua <= 0) return 0.0;
  const double best_depth = (p.frustum.ncp_m + p.frustum.fcp_m) / 2;
  const double ud =
      kernel(std::abs(g.axis.dot(d) - best_depth), (p.frustum.fcp_m - p.frustum.ncp_m) / 2);
  if (ud <= 0) return 0.0;
  double un = 0.0;
  const Eigen::Vector3d to_camera = -d;
  for (std::size_t i = 0; i < pr.lines.size(); ++i) {
    if (pr.active[i])
      un = std::max(un, kernel(angle_between(to_camera, pr.lines[i]), p.normal_angle_rad));
  }
  if (un <= 0) return 0.0;
  if (!in_view(g, pr, p)) return 0.0;
  return ua * ud * un;
}

double tau_of(const NbvParameters& p, const std::string& type) {
  auto it = p.detection_seconds.find(type);
  return it == p.detection_seconds.end() ? 3.0 : it->second;
}

}  // namespace

NbvPrediction make_prediction(const std::string& type, const std::string& instance_id,
                              const Pose& pose, const std::vector<Eigen::Vector3d>& lines,
                              const scene::OrientedBox* box) {
  NbvPrediction p;
  p.type = type;
  p.instance_id = instance_id;
  p.position = pose.position;
  for (const auto& l : lines) {
    p.lines.push_back((pose.orientation * l).normalized());
    p.active.push_back(1);
  }
  if (box) {
    const Eigen::Matrix3d R = pose.orientation.toRotationMatrix();
    p.box_offset = R * box->center;
    p.box_half_axes = R * box->half_axes;
  }
  return p;
}

std::vector<NbvPrediction> remove_invalidated(std::vector<NbvPrediction> predictions,
                                              double ratio) {
  std::vector<NbvPrediction> kept;
  for (auto& pr : predictions) {
    const auto inactive = std::count(pr.active.begin(), pr.active.end(), 0);
    if (pr.active.empty() ||
        static_cast<double>(inactive) >= ratio * static_cast<double>(pr.active.size()))
      continue;
    kept.push_back(std::move(pr));
  }
  return kept;
}

int invalidate(std::vector<NbvPrediction>& predictions, const Pose& view,
               const std::vector<std::string>& types, const NbvParameters& params) {
  const std::set<std::string> searched(types.begin(), types.end());
  const ViewGeometry g = view_geometry(view, params.robot.stereo_baseline_m);
  int count = 0;
  for (auto& pr : predictions) {
    if (!searched.count(pr.type) || !in_view(g, pr, params)) continue;
    const Eigen::Vector3d to_camera = g.centre - pr.position;
    for (std::size_t i = 0; i < pr.lines.size(); ++i) {
      if (pr.active[i] && angle_between(to_camera, pr.lines[i]) < params.update_angle_rad) {
        pr.active[i] = 0;
        ++count;
      }
    }
  }
  return count;
}

std::vector<Eigen::Quaterniond> spiral_orientations(int samples, double tilt_min, double tilt_max) {
  std::vector<Eigen::Quaterniond> out;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  const double N = samples;
  for (int k = 0; k < samples; ++k) {
    const double z = 1.0 - 1.0 / N - 2.0 * k / N;
    const double lambda = k * golden;
    const double rxy = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double el = std::asin(z);
    if (el < tilt_min - 1e-12 || el > tilt_max + 1e-12) continue;
    const double az = std::atan2(rxy * std::sin(lambda), rxy * std::cos(lambda));
    out.push_back(Eigen::Quaterniond(Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) *
                                     Eigen::AngleAxisd(-el, Eigen::Vector3d::UnitY())));
  }
  return out;
}

// ---- object-set choice (§6.7) ----

namespace {
double reward(const std::vector<std::size_t>& s, const std::vector<double>& utility,
              const std::vector<double>& tau, double tau_sum, double u_max, double movement,
              const NbvParameters& p) {
  double u = 0.0, t = 0.0;
  for (auto i : s) {
    u += utility[i];
    t += tau[i];
  }
  const double i_rec = tau_sum > 0 ? 1.0 - t / tau_sum : 1.0;
  return (p.w_utility * u / u_max + movement + p.w_recog * i_rec) / p.normalizer();
}
}  // namespace

SubsetChoice choose_object_set(const std::vector<std::string>& types,
                               const std::vector<double>& utility, const std::vector<double>& tau,
                               double u_max, double movement, const NbvParameters& p) {
  SubsetChoice out;
  double tau_sum = 0.0;
  for (double t : tau) tau_sum += t;
  std::vector<std::pair<double, std::size_t>> gains;  // (g_t, index) for U_t > 0
  for (std::size_t i = 0; i < types.size(); ++i) {
    if (utility[i] <= 0) continue;
    const double g =
        p.w_utility * utility[i] / u_max - (tau_sum > 0 ? p.w_recog * tau[i] / tau_sum : 0.0);
    gains.emplace_back(g, i);
  }
  if (gains.empty()) return out;
  std::sort(gains.begin(), gains.end(), [&](const auto& a, const auto& b) {
    if (a.first != b.first) return a.first > b.first;
    return types[a.second] < types[b.second];
  });
  for (const auto& [g, i] : gains) {
    if (g > 0) out.chosen.push_back(i);
  }
  if (out.chosen.empty()) out.chosen.push_back(gains.front().second);
  std::sort(out.chosen.begin(), out.chosen.end());
  out.rating = reward(out.chosen, utility, tau, tau_sum, u_max, movement, p);
  return out;
}

SubsetChoice choose_object_set_brute_force(const std::vector<std::string>& types,
                                           const std::vector<double>& utility,
                                           const std::vector<double>& tau, double u_max,
                                           double movement, const NbvParameters& p) {
  SubsetChoice best;
  double tau_sum = 0.0;
  for (double t : tau) tau_sum += t;
  const std::size_t n = types.size();
  bool have = false;
  for (std::size_t mask = 1; mask < (std::size_t{1} << n); ++mask) {
    std::vector<std::size_t> s;
    double u = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (mask & (std::size_t{1} << i)) {
        s.push_back(i);
        u += utility[i];
      }
    }
    if (u <= 0) continue;
    const double r = reward(s, utility, tau, tau_sum, u_max, movement, p);
    if (!have || r > best.rating) {
      have = true;
      best.rating = r;
      best.chosen = s;
    }
  }
  return best;
}

// ---- planning (§6.8–6.9) ----

namespace {

struct Candidate {
  Eigen::Vector2d xy;
  int orientation = -1;  // index into the kept orientations; -1 = the previous best's own
  Eigen::Quaterniond q;
  std::vector<double> utility;  // per type
  double total = 0.0;
};

struct Rated {
  Candidate cand;
  robot::RobotConfiguration config;
  robot::InverseCosts costs;
  SubsetChoice choice;
};

// Predictions bucketed on xy cells of size `cell` for range queries.
class PredictionIndex {
 public:
  PredictionIndex(const std::vector<NbvPrediction>& preds, double cell)
      : preds_(preds), cell_(cell) {
    for (std::size_t i = 0; i < preds.size(); ++i)
      cells_[key(preds[i].position.x(), preds[i].position.y())].push_back(static_cast<int>(i));
  }
  template <class F>
  void within(const Eigen::Vector3d& c, double radius, F&& f) const {
    const long long cx = static_cast<long long>(std::floor(c.x() / cell_));
    const long long cy = static_cast<long long>(std::floor(c.y() / cell_));
    const long long reach = static_cast<long long>(std::ceil(radius / cell_));
    const double r2 = radius * radius;
    for (long long dx = -reach; dx <= reach; ++dx) {
      for (long long dy = -reach; dy <= reach; ++dy) {
        auto it = cells_.find(pack(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (int i : it->second) {
          if ((preds_[i].position - c).squaredNorm() <= r2) f(i);
        }
      }
    }
  }

 private:
  static std::uint64_t pack(long long x, long long y) {
    return (static_cast<std::uint64_t>(x + (1ll << 31)) << 32) ^
           static_cast<std::uint64_t>(y + (1ll << 31));
  }
  std::uint64_t key(double x, double y) const {
    return pack(static_cast<long long>(std::floor(x / cell_)),
                static_cast<long long>(std::floor(y / cell_)));
  }
  const std::vector<NbvPrediction>& preds_;
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<int>> cells_;
};

}  // namespace

NbvResult plan(const NbvRequest& request) {
  const NbvParameters& p = request.parameters;
  p.validate();
  ASR_REQUIRE(!request.predictions.empty(), "/predictions", "must hold at least one prediction");
  NbvResult result;

  // §6.2: earlier views count against the cloud; objects with most lines gone drop out.
  std::vector<NbvPrediction> preds = request.predictions;
  for (const auto& uv : request.used_views) invalidate(preds, uv.view, uv.object_types, p);
  std::vector<NbvPrediction> active =
      remove_invalidated(std::move(preds), p.deactivated_ratio_remove);
  result.predictions_used = active.size();
  if (active.empty()) {
    result.reason = "no_active_predictions";
    return result;
  }
  std::vector<std::string> types;
  for (const auto& pr : active) types.push_back(pr.type);
  std::sort(types.begin(), types.end());
  types.erase(std::unique(types.begin(), types.end()), types.end());
  std::map<std::string, std::size_t> type_index;
  for (std::size_t i = 0; i < types.size(); ++i) type_index[types[i]] = i;
  std::vector<double> tau;
  for (const auto& t : types) tau.push_back(tau_of(p, t));
  std::vector<std::size_t> pred_type(active.size());
  for (std::size_t i = 0; i < active.size(); ++i) pred_type[i] = type_index[active[i].type];

  const double h = p.robot.head_height_m;
  const double fcp = p.frustum.fcp_m;
  const double reach = fcp + p.robot.stereo_baseline_m;
  const PredictionIndex index(active, std::max(0.25, reach));
  const auto orientations =
      spiral_orientations(p.orientation_samples, p.robot.tilt_min_rad, p.robot.tilt_max_rad);
  if (orientations.empty()) {
    result.reason = "no_orientation_within_tilt_limits";
    return result;
  }
  // Orientation frames, and a direction lookup: for 2°×2° cells of (elevation, azimuth), the
  // orientations whose axis may lie within the u_a cone of a direction in the cell.
  const double cone = std::min(p.frustum.fovx_rad, p.frustum.fovy_rad) / 2;
  const double cos_cone = std::cos(cone);
  std::vector<Eigen::Vector3d> axes, ys, zs;
  for (const auto& q : orientations) {
    const Eigen::Matrix3d R = q.toRotationMatrix();
    axes.push_back(R.col(0));
    ys.push_back(R.col(1));
    zs.push_back(R.col(2));
  }
  constexpr int kElCells = 90, kAzCells = 180;
  const double cell = kPi / kElCells;  // 2°
  std::vector<std::vector<int>> lookup(static_cast<std::size_t>(kElCells) * kAzCells);
  {
    const double margin = cone + cell;  // the cell's half-diagonal is below one cell size
    const double cos_margin = std::cos(std::min(kPi, margin));
    for (int e = 0; e < kElCells; ++e) {
      for (int a = 0; a < kAzCells; ++a) {
        const double el = -kPi / 2 + (e + 0.5) * cell, az = -kPi + (a + 0.5) * cell;
        const Eigen::Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                  std::sin(el));
        for (std::size_t k = 0; k < axes.size(); ++k) {
          if (axes[k].dot(dir) > cos_margin)
            lookup[static_cast<std::size_t>(e) * kAzCells + a].push_back(static_cast<int>(k));
        }
      }
    }
  }
  auto cell_of = [&](const Eigen::Vector3d& dn) {
    const int e =
        std::clamp(static_cast<int>((std::asin(std::clamp(dn.z(), -1.0, 1.0)) + kPi / 2) / cell), 0,
                   kElCells - 1);
    const int a =
        std::clamp(static_cast<int>((std::atan2(dn.y(), dn.x()) + kPi) / cell), 0, kAzCells - 1);
    return static_cast<std::size_t>(e) * kAzCells + a;
  };
  const double best_depth = (p.frustum.ncp_m + p.frustum.fcp_m) / 2;
  const double depth_range = (p.frustum.fcp_m - p.frustum.ncp_m) / 2;
  const double half_b = p.robot.stereo_baseline_m / 2;
  const double cos_normal = std::cos(p.normal_angle_rad);
  const FrustumPlanes planes(p.frustum);
  // Inside the frusta of the cameras at ±B/2 along the view y axis (§6.3): the camera frames are
  // the view frame shifted along y. `x` is the box centre in the view frame, `box` its half axes.
  auto stereo_sees = [&](const Eigen::Vector3d& x, const Eigen::Matrix3d* box) {
    const Eigen::Vector3d l = x - Eigen::Vector3d(0, half_b, 0),
                          r = x + Eigen::Vector3d(0, half_b, 0);
    if (!box) return seen_by(p.frustum_mode, planes.room(l) >= 0, planes.room(r) >= 0);
    return seen_by(p.frustum_mode, planes.room(l, *box) >= 0, planes.room(r, *box) >= 0);
  };

  const Pose current_view = robot::view_pose(p.robot, request.current);
  const Eigen::Vector2d a0 = current_view.position.head<2>();
  // R0: the active predictions' xy bounding box grown by fcp, within the map.
  Eigen::Vector2d lo(std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (const auto& pr : active) {
    lo = lo.cwiseMin(pr.position.head<2>());
    hi = hi.cwiseMax(pr.position.head<2>());
  }
  lo.array() -= fcp;
  hi.array() += fcp;
  if (request.cost_grid) {
    lo = lo.cwiseMax(Eigen::Vector2d(request.cost_grid->min_x(), request.cost_grid->min_y()));
    hi = hi.cwiseMin(Eigen::Vector2d(request.cost_grid->max_x(), request.cost_grid->max_y()));
  }
  if ((hi.array() < lo.array()).any()) {
    result.reason = "predictions_outside_map";
    return result;
  }
  double L = 0.0;
  for (const Eigen::Vector2d& corner :
       {lo, hi, Eigen::Vector2d(lo.x(), hi.y()), Eigen::Vector2d(hi.x(), lo.y())}) {
    L = std::max(L, (corner - a0).cwiseAbs().maxCoeff());
  }
  double r = p.hex_radius_m;
  Eigen::Vector2d a = a0;

  auto position_ok = [&](const Eigen::Vector2d& xy) {
    if (request.cost_grid) {
      const int v = request.cost_grid->value_at(xy.x(), xy.y());
      if (v < 0 || v > p.occupancy_threshold) return false;
    }
    bool near = false;
    index.within(Eigen::Vector3d(xy.x(), xy.y(), h), fcp, [&](int) { near = true; });
    return near;
  };
  // Utilities of every orientation at one camera position (§6.4), the same values as
  // utility() but sharing the per-prediction work (u_n, direction) across orientations.
  struct Scratch {
    std::vector<double> acc;  // orientation × type
    std::vector<char> touched;
  };
  auto rate_position = [&](const Eigen::Vector2d& xy, std::vector<Candidate>& out,
                           std::size_t& evaluated, Scratch& scratch) {
    auto& acc = scratch.acc;
    auto& touched = scratch.touched;
    touched.resize(axes.size());
    const Eigen::Vector3d c(xy.x(), xy.y(), h);
    acc.assign(axes.size() * types.size(), 0.0);
    std::fill(touched.begin(), touched.end(), 0);
    index.within(c, reach, [&](int i) {
      const NbvPrediction& pr = active[i];
      const Eigen::Vector3d d = pr.position - c;
      const double dist = d.norm();
      if (dist < 1e-12) return;
      const Eigen::Vector3d dn = d / dist;
      // u_n: the best active line towards the camera.
      double best_dot = -2.0;
      for (std::size_t l = 0; l < pr.lines.size(); ++l) {
        if (pr.active[l]) best_dot = std::max(best_dot, -dn.dot(pr.lines[l]));
      }
      if (!(best_dot > cos_normal)) return;
      const double un = geometry::kernel_of_cos(best_dot, p.normal_angle_rad);
      if (un <= 0) return;
      const bool has_box = !pr.box_half_axes.isZero(0.0);
      for (int k : lookup[cell_of(dn)]) {
        const double cos_a = axes[k].dot(dn);
        if (!(cos_a > cos_cone)) continue;
        const double ua = geometry::kernel_of_cos(cos_a, cone);
        if (ua <= 0) continue;
        const double depth = axes[k].dot(d);
        const double ud = kernel(std::abs(depth - best_depth), depth_range);
        if (ud <= 0) continue;
        if (!has_box) {
          if (!stereo_sees(Eigen::Vector3d(depth, ys[k].dot(d), zs[k].dot(d)), nullptr)) continue;
        } else {  // the box centre and half axes in the view frame
          const Eigen::Vector3d db = d + pr.box_offset;
          Eigen::Matrix3d box;
          box.row(0) = axes[k].transpose() * pr.box_half_axes;
          box.row(1) = ys[k].transpose() * pr.box_half_axes;
          box.row(2) = zs[k].transpose() * pr.box_half_axes;
          if (!stereo_sees(Eigen::Vector3d(axes[k].dot(db), ys[k].dot(db), zs[k].dot(db)), &box))
            continue;
        }
        acc[static_cast<std::size_t>(k) * types.size() + pred_type[i]] += ua * ud * un;
        touched[k] = 1;
      }
    });
    evaluated += axes.size();
    for (std::size_t k = 0; k < axes.size(); ++k) {
      if (!touched[k]) continue;
      Candidate cand;
      cand.xy = xy;
      cand.orientation = static_cast<int>(k);
      cand.q = orientations[k];
      cand.utility.assign(acc.begin() + static_cast<long>(k * types.size()),
                          acc.begin() + static_cast<long>((k + 1) * types.size()));
      for (double u : cand.utility) cand.total += u;
      if (cand.total > 0) out.push_back(std::move(cand));
    }
  };
  auto rerate = [&](const Candidate& prev) {
    Candidate cand = prev;
    cand.utility.assign(types.size(), 0.0);
    cand.total = 0.0;
    const Eigen::Vector3d c(prev.xy.x(), prev.xy.y(), h);
    const ViewGeometry g = view_geometry(Pose(c, prev.q), p.robot.stereo_baseline_m);
    index.within(c, reach, [&](int i) { cand.utility[pred_type[i]] += utility(g, active[i], p); });
    for (double u : cand.utility) cand.total += u;
    return cand;
  };

  std::optional<Rated> previous;
  std::optional<Rated> best_overall;
  int step = 0;
  for (; step < p.max_iterations; ++step) {
    // Candidate positions: the alignment point and the top/bottom corners of a pointy-top
    // hexagonal tiling with circumradius r, one hexagon centred on a.
    std::vector<Eigen::Vector2d> positions;
    auto inside = [&](const Eigen::Vector2d& xy) {
      if ((xy - a).cwiseAbs().maxCoeff() > L + 1e-12) return false;
      if (step == 0 && ((xy.array() < lo.array()).any() || (xy.array() > hi.array()).any()))
        return false;
      if (request.cost_grid &&
          (xy.x() < request.cost_grid->min_x() || xy.y() < request.cost_grid->min_y() ||
           xy.x() > request.cost_grid->max_x() || xy.y() > request.cost_grid->max_y())) {
        return false;
      }
      return true;
    };
    if (inside(a) && position_ok(a)) positions.push_back(a);
    const double dx = std::sqrt(3.0) * r, dy = 1.5 * r;
    const long long nj = static_cast<long long>(std::ceil(L / dy)) + 1;
    const long long ni = static_cast<long long>(std::ceil(L / dx)) + 1;
    for (long long j = -nj; j <= nj; ++j) {
      const double shift = (j % 2 != 0) ? dx / 2 : 0.0;
      for (long long i = -ni; i <= ni; ++i) {
        if ((i & 1023) == 0) stop_if_requested(request.stop);
        const Eigen::Vector2d centre(a.x() + i * dx + shift, a.y() + j * dy);
        for (double sign : {1.0, -1.0}) {
          const Eigen::Vector2d corner(centre.x(), centre.y() + sign * r);
          if (inside(corner) && position_ok(corner)) positions.push_back(corner);
        }
      }
    }
    // Pass 1: utilities, U_max.
    std::vector<Candidate> candidates;
    {
      // Positions are rated in parallel chunks and merged in position order, so the result
      // does not depend on the thread count.
      const std::size_t threads = std::max<std::size_t>(
          1, std::min<std::size_t>(static_cast<std::size_t>(std::max(1, p.threads)),
                                   positions.size() / 64 + 1));
      std::vector<std::vector<Candidate>> parts(threads);
      std::vector<std::size_t> counts(threads, 0);
      auto work = [&](std::size_t t) {
        Scratch scratch;
        const std::size_t begin = positions.size() * t / threads,
                          end = positions.size() * (t + 1) / threads;
        for (std::size_t i = begin; i < end; ++i) {
          if ((i & 63) == 0 && request.stop.stop_requested()) return;  // checked after the join
          rate_position(positions[i], parts[t], counts[t], scratch);
        }
      };
      std::vector<std::thread> pool;
      for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(work, t);
      work(0);
      for (auto& th : pool) th.join();
      stop_if_requested(request.stop);
      for (std::size_t t = 0; t < threads; ++t) {
        result.candidates_evaluated += counts[t];
        candidates.insert(candidates.end(), std::make_move_iterator(parts[t].begin()),
                          std::make_move_iterator(parts[t].end()));
      }
    }
    if (previous) {
      Candidate prev = rerate(previous->cand);
      if (prev.total > 0) candidates.push_back(std::move(prev));
    }
    const std::size_t grid_candidates = candidates.size();
    if (candidates.empty()) {
      if (step == 0) {
        result.reason = "no_view_with_utility";
        return result;
      }
      break;
    }
    for (const auto& extra : request.extra_views) {
      Candidate e;
      e.xy = extra.position.head<2>();
      e.q = extra.orientation;
      candidates.push_back(rerate(e));
    }
    double u_max = 0.0;
    for (const auto& c : candidates) u_max = std::max(u_max, c.total);
    // Pass 2: IK, costs, object set, reward.
    std::optional<Rated> best;
    result.extra_ratings.assign(request.extra_views.size(), 0.0);
    for (std::size_t ci = 0; ci < candidates.size(); ++ci) {
      const Candidate& cand = candidates[ci];
      if (cand.total <= 0) continue;
      const Pose view(Eigen::Vector3d(cand.xy.x(), cand.xy.y(), h), cand.q);
      const auto config = robot::inverse_kinematics(p.robot, view, request.current);
      if (!config) continue;
      if (request.cost_grid) {
        const int v = request.cost_grid->value_at(config->x, config->y);
        if (v < 0 || v > p.occupancy_threshold) continue;
      }
      robot::InverseCosts costs =
          robot::movement_costs(p.robot, request.current, *config, p.sigma_m, p.w_pan, p.w_tilt);
      const double movement =
          p.w_base * costs.base_translation + costs.ptu + p.w_rot * costs.base_rotation;
      SubsetChoice choice = choose_object_set(types, cand.utility, tau, u_max, movement, p);
      if (choice.chosen.empty()) continue;
      // Only views whose searched set reaches the minimum utility compete (§6.11): a cheap view
      // that sees next to nothing must not hide a worthwhile one.
      double chosen_utility = 0.0;
      for (auto i : choice.chosen) chosen_utility += cand.utility[i];
      if (chosen_utility < p.min_utility && ci < grid_candidates) continue;
      if (ci >= grid_candidates) {
        result.extra_ratings[ci - grid_candidates] = choice.rating;
        continue;
      }
      if (!best || choice.rating > best->choice.rating)
        best = Rated{cand, *config, costs, std::move(choice)};
    }
    if (!best) {
      if (step == 0) {
        result.reason = "no_reachable_view";
        return result;
      }
      break;
    }
    result.utility_max = u_max;
    const bool converged =
        previous && std::abs(best->choice.rating - previous->choice.rating) < p.rating_epsilon;
    previous = best;
    best_overall = best;
    if (converged || step + 1 >= p.max_iterations || r / 2 < p.min_hex_radius_m) {
      ++step;
      break;
    }
    a = best->cand.xy;
    L /= 2;
    r /= 2;
  }
  result.iterations = step;
  const Rated& b = *best_overall;
  double tau_sum = 0.0, tau_chosen = 0.0, u = 0.0;
  for (double t : tau) tau_sum += t;
  for (auto i : b.choice.chosen) {
    tau_chosen += tau[i];
    u += b.cand.utility[i];
    result.object_types.push_back(types[i]);
  }
  result.view = Pose(Eigen::Vector3d(b.cand.xy.x(), b.cand.xy.y(), h), b.cand.q);
  result.configuration = b.config;
  result.costs = b.costs;
  result.costs.recognition = tau_sum > 0 ? 1.0 - tau_chosen / tau_sum : 1.0;
  result.utility = u;
  result.rating = b.choice.rating;
  if (u < p.min_utility) {
    result.reason = "utility_below_minimum";
    return result;
  }
  result.found = true;
  return result;
}

}  // namespace asr::nbv
