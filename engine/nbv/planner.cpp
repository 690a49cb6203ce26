#include "engine/nbv/planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "engine/common/check.hpp"
#include "engine/geometry/kernel.hpp"
#include "engine/nbv/candidates.hpp"
#include "engine/nbv/view_rating.hpp"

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

namespace {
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
  const ViewGeometry g = view_geometry(view, params);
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

// A candidate with its robot configuration, movement costs and chosen object set.
struct Rated {
  Candidate cand;
  robot::RobotConfiguration config;
  robot::InverseCosts costs;
  SubsetChoice choice;
};

// What one plan works with, fixed across its refinement steps.
struct PlanContext {
  const NbvRequest& request;
  const NbvParameters& p;
  const TypedPredictions& cloud;
  const ViewRater& rater;
  std::vector<double> tau;  // detection seconds per type
  SearchArea area;
};

// §6.2: earlier views count against the cloud; objects with most lines gone drop out.
std::vector<NbvPrediction> active_predictions(const NbvRequest& request) {
  std::vector<NbvPrediction> preds = request.predictions;
  for (const auto& uv : request.used_views)
    invalidate(preds, uv.view, uv.object_types, request.parameters);
  return remove_invalidated(std::move(preds), request.parameters.deactivated_ratio_remove);
}

bool free_to_stand(const PlanContext& ctx, double x, double y) {
  const scene::CostGrid* grid = ctx.request.cost_grid;
  if (!grid) return true;
  const int v = grid->value_at(x, y);
  return v >= 0 && v <= ctx.p.occupancy_threshold;
}

// A camera position worth rating: in the first step within R0, always within the map, where the
// robot may stand, with a prediction within the far clipping plane.
bool position_ok(const PlanContext& ctx, const Eigen::Vector2d& xy, bool first_step) {
  const auto& area = ctx.area;
  if (first_step && ((xy.array() < area.lo.array()).any() || (xy.array() > area.hi.array()).any()))
    return false;
  if (const scene::CostGrid* grid = ctx.request.cost_grid) {
    if (xy.x() < grid->min_x() || xy.y() < grid->min_y() || xy.x() > grid->max_x() ||
        xy.y() > grid->max_y())
      return false;
  }
  return free_to_stand(ctx, xy.x(), xy.y()) && ctx.rater.near_predictions(xy);
}

// Pass 1 (§6.4): the candidates of every position with a utility. Positions are rated in chunks
// on the request's executor and merged in position order, so the result does not depend on the
// thread count.
std::vector<Candidate> rate_positions(const PlanContext& ctx,
                                      const std::vector<Eigen::Vector2d>& positions,
                                      std::size_t& evaluated) {
  Executor& executor = ctx.request.executor ? *ctx.request.executor : inline_executor();
  const std::size_t parallel = executor.concurrency();
  const std::size_t chunks =
      parallel <= 1 ? 1 : std::max<std::size_t>(1, std::min(4 * parallel, positions.size() / 64));
  std::vector<std::vector<Candidate>> parts(chunks);
  executor.run(chunks, [&](std::size_t t) {
    ViewRater::Scratch scratch;
    const std::size_t begin = positions.size() * t / chunks,
                      end = positions.size() * (t + 1) / chunks;
    for (std::size_t i = begin; i < end; ++i) {
      if ((i & 63) == 0) stop_if_requested(ctx.request.stop);
      ctx.rater.rate_position(positions[i], parts[t], scratch);
    }
  });
  evaluated += positions.size() * ctx.rater.orientations().size();
  std::vector<Candidate> out;
  for (auto& part : parts)
    out.insert(out.end(), std::make_move_iterator(part.begin()),
               std::make_move_iterator(part.end()));
  return out;
}

// Pass 2 (§6.5–6.7, §6.11): inverse kinematics, movement costs, the object set and the reward of
// each candidate. Returns the best of the first `grid_count`; the rest are the request's extra
// views, whose ratings go to `extra_ratings`. `below_minimum`: a reachable view was passed over
// because its object set falls short of min_utility.
std::optional<Rated> choose_best(const PlanContext& ctx, const std::vector<Candidate>& candidates,
                                 std::size_t grid_count, double u_max,
                                 std::vector<double>& extra_ratings, bool& below_minimum) {
  const NbvParameters& p = ctx.p;
  const auto& current = ctx.request.current;
  std::optional<Rated> best;
  extra_ratings.assign(candidates.size() - grid_count, 0.0);
  for (std::size_t ci = 0; ci < candidates.size(); ++ci) {
    const Candidate& cand = candidates[ci];
    if (cand.total <= 0) continue;
    const geometry::Pose view(Eigen::Vector3d(cand.xy.x(), cand.xy.y(), p.robot.head_height_m),
                              cand.q);
    const auto config = robot::inverse_kinematics(p.robot, view, current);
    if (!config || !free_to_stand(ctx, config->x, config->y)) continue;
    robot::InverseCosts costs =
        robot::movement_costs(p.robot, current, *config, p.sigma_m, p.w_pan, p.w_tilt);
    const double movement =
        p.w_base * costs.base_translation + costs.ptu + p.w_rot * costs.base_rotation;
    SubsetChoice choice =
        choose_object_set(ctx.cloud.types, cand.utility, ctx.tau, u_max, movement, p);
    if (choice.chosen.empty()) continue;
    if (ci >= grid_count) {
      extra_ratings[ci - grid_count] = choice.rating;
      continue;
    }
    // Only views whose searched set reaches the minimum utility compete (§6.11): a cheap view
    // that sees next to nothing must not hide a worthwhile one.
    double chosen_utility = 0.0;
    for (auto i : choice.chosen) chosen_utility += cand.utility[i];
    if (chosen_utility < p.min_utility) {
      below_minimum = true;
      continue;
    }
    if (!best || choice.rating > best->choice.rating)
      best = Rated{cand, *config, costs, std::move(choice)};
  }
  return best;
}

// The refinement (§6.9): rate a hexagonal grid around the alignment point, move the point to the
// best view and halve the grid, until the rating changes by less than ε or the radius or the
// steps run out. The best view of the last step, or nullopt with result.status set.
std::optional<Rated> refine(const PlanContext& ctx, Eigen::Vector2d a, NbvResult& result) {
  const NbvParameters& p = ctx.p;
  double r = p.hex_radius_m, half_extent = ctx.area.half_extent;
  std::optional<Rated> previous;
  int step = 0;
  for (; step < p.max_iterations; ++step) {
    const bool first = step == 0;
    const auto positions = hex_positions(
        a, r, half_extent, [&](const Eigen::Vector2d& xy) { return position_ok(ctx, xy, first); },
        ctx.request.stop);
    std::vector<Candidate> candidates = rate_positions(ctx, positions, result.candidates_evaluated);
    if (previous) {  // the previous best competes again, rated as it is now
      Candidate again = ctx.rater.rate_view(previous->cand.xy, previous->cand.q);
      again.orientation = previous->cand.orientation;
      if (again.total > 0) candidates.push_back(std::move(again));
    }
    const std::size_t grid_count = candidates.size();
    if (candidates.empty()) {
      if (first) result.status = NbvStatus::NoViewWithUtility;
      break;
    }
    for (const auto& extra : ctx.request.extra_views)
      candidates.push_back(ctx.rater.rate_view(extra.position.head<2>(), extra.orientation));
    double u_max = 0.0;
    for (const auto& c : candidates) u_max = std::max(u_max, c.total);
    bool below_minimum = false;
    auto best =
        choose_best(ctx, candidates, grid_count, u_max, result.extra_ratings, below_minimum);
    if (!best) {
      if (first)
        result.status = below_minimum ? NbvStatus::UtilityBelowMinimum : NbvStatus::NoReachableView;
      break;
    }
    result.utility_max = u_max;
    const bool converged =
        previous && std::abs(best->choice.rating - previous->choice.rating) < p.rating_epsilon;
    previous = std::move(best);
    if (converged || step + 1 >= p.max_iterations || r / 2 < p.min_hex_radius_m) {
      ++step;
      break;
    }
    a = previous->cand.xy;
    half_extent /= 2;
    r /= 2;
  }
  result.iterations = step;
  return previous;
}

// The result for the best view: its pose, configuration, searched types, utility and costs.
NbvResult describe(const PlanContext& ctx, const Rated& b, NbvResult result) {
  double tau_sum = 0.0, tau_chosen = 0.0, u = 0.0;
  for (double t : ctx.tau) tau_sum += t;
  for (auto i : b.choice.chosen) {
    tau_chosen += ctx.tau[i];
    u += b.cand.utility[i];
    result.object_types.push_back(ctx.cloud.types[i]);
  }
  result.view = geometry::Pose(
      Eigen::Vector3d(b.cand.xy.x(), b.cand.xy.y(), ctx.p.robot.head_height_m), b.cand.q);
  result.configuration = b.config;
  result.costs = b.costs;
  result.costs.recognition = tau_sum > 0 ? 1.0 - tau_chosen / tau_sum : 1.0;
  result.utility = u;
  result.rating = b.choice.rating;
  result.status = u < ctx.p.min_utility ? NbvStatus::UtilityBelowMinimum : NbvStatus::Found;
  return result;
}

NbvResult not_found(NbvResult result, NbvStatus status) {
  result.status = status;
  return result;
}

}  // namespace

NbvResult plan(const NbvRequest& request) {
  const NbvParameters& p = request.parameters;
  p.validate();
  ASR_REQUIRE(!request.predictions.empty(), "/predictions", "must hold at least one prediction");
  NbvResult result;
  const TypedPredictions cloud = with_types(active_predictions(request));
  result.predictions_used = cloud.predictions.size();
  if (cloud.predictions.empty()) return not_found(result, NbvStatus::NoActivePredictions);
  auto orientations =
      spiral_orientations(p.orientation_samples, p.robot.tilt_min_rad, p.robot.tilt_max_rad);
  if (orientations.empty()) return not_found(result, NbvStatus::NoOrientationWithinTiltLimits);
  const ViewRater rater(cloud, std::move(orientations), p);
  const Eigen::Vector2d a0 = robot::view_pose(p.robot, request.current).position.head<2>();
  const auto area = search_area(cloud.predictions, p.frustum.fcp_m, request.cost_grid, a0);
  if (!area) return not_found(result, NbvStatus::PredictionsOutsideMap);
  std::vector<double> tau;
  for (const auto& t : cloud.types) tau.push_back(tau_of(p, t));
  const PlanContext ctx{request, p, cloud, rater, std::move(tau), *area};
  const auto best = refine(ctx, a0, result);
  if (!best) return result;
  return describe(ctx, *best, std::move(result));
}

}  // namespace asr::nbv
