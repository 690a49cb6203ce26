#include "engine/nbv/planner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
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

namespace {
// Whether a prediction stays in the cloud: it has lines and fewer than `ratio` of them are
// inactive.
bool stays_active(const NbvPrediction& pr, double ratio) {
  const auto inactive = std::count(pr.active.begin(), pr.active.end(), 0);
  return !pr.active.empty() &&
         static_cast<double>(inactive) < ratio * static_cast<double>(pr.active.size());
}
}  // namespace

std::vector<NbvPrediction> remove_invalidated(std::vector<NbvPrediction> predictions,
                                              double ratio) {
  std::vector<NbvPrediction> kept;
  for (auto& pr : predictions)
    if (stays_active(pr, ratio)) kept.push_back(std::move(pr));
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
  double base_reach;  // robot::max_base_distance_from_view, for the rating bound
};

// §6.2: earlier views count against the cloud; objects with most lines gone drop out. The
// request's own predictions (not copied: a cloud holds thousands) where that changes nothing.
TypedPredictions active_predictions(const NbvRequest& request) {
  const double ratio = request.parameters.deactivated_ratio_remove;
  if (request.used_views.empty() &&
      std::all_of(request.predictions.begin(), request.predictions.end(),
                  [ratio](const NbvPrediction& pr) { return stays_active(pr, ratio); }))
    return with_types_of(request.predictions);
  std::vector<NbvPrediction> preds = request.predictions;
  for (const auto& uv : request.used_views)
    invalidate(preds, uv.view, uv.object_types, request.parameters);
  return with_types(remove_invalidated(std::move(preds), ratio));
}

bool free_to_stand(const PlanContext& ctx, double x, double y) {
  const scene::CostGrid* grid = ctx.request.cost_grid;
  return !grid || grid->standable(x, y, ctx.p.occupancy_threshold);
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

Executor& executor_of(const PlanContext& ctx) {
  return ctx.request.executor ? *ctx.request.executor : inline_executor();
}

// slice(begin, end) for `slices` contiguous slices of [0, n), side by side on `executor`. Which
// item lands in which slice changes nothing that is computed.
template <class Slice>
void run_slices(Executor& executor, std::size_t n, std::size_t slices, Slice&& slice) {
  if (slices == 0) return;
  executor.run(slices, [&](std::size_t t) { slice(n * t / slices, n * (t + 1) / slices); });
}

// f(i) for i in [0, n), in slices on the request's executor (each i written by one task); on
// this thread below kMinSliced items, where handing them out costs more than they take.
constexpr std::size_t kMinSliced = 256;
template <class F>
void for_slices(const PlanContext& ctx, std::size_t n, F&& f) {
  Executor& executor = executor_of(ctx);
  const std::size_t slices =
      executor.concurrency() <= 1 || n < kMinSliced ? 1 : 4 * executor.concurrency();
  run_slices(executor, n, slices, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      if ((i & 15) == 0) stop_if_requested(ctx.request.stop);
      f(i);
    }
  });
}

// The grid positions of one step that position_ok keeps, in grid order. They are tested in
// blocks on the executor while the grid is laid out, so that only a block and the kept
// positions are ever stored (a fine grid over a large map holds millions that see nothing).
constexpr std::size_t kPositionBlock = 4096;
std::vector<Eigen::Vector2d> step_positions(const PlanContext& ctx, const Eigen::Vector2d& a,
                                            double r, double half_extent, bool first) {
  std::vector<Eigen::Vector2d> kept, block;
  std::vector<char> ok;
  const auto test_block = [&] {
    ok.assign(block.size(), 0);
    for_slices(ctx, block.size(),
               [&](std::size_t i) { ok[i] = position_ok(ctx, block[i], first); });
    for (std::size_t i = 0; i < block.size(); ++i)
      if (ok[i]) kept.push_back(block[i]);
    block.clear();
  };
  hex_positions(
      a, r, half_extent,
      [&](const Eigen::Vector2d& xy) {
        block.push_back(xy);
        if (block.size() == kPositionBlock) test_block();
        return false;  // kept by test_block
      },
      ctx.request.stop);
  test_block();
  return kept;
}

// f(j, scratch) for j in [0, n), in chunks on the request's executor, each chunk with its own
// scratch of the rater. The chunks are small (two positions or more): a position near the
// predictions costs many times one at the edge of their reach, and the threads take chunks as
// they finish.
template <class F>
void for_positions(const PlanContext& ctx, std::size_t n, F&& f) {
  Executor& executor = executor_of(ctx);
  const std::size_t parallel = executor.concurrency();
  const std::size_t chunks =
      parallel <= 1 ? 1 : std::max<std::size_t>(1, std::min(8 * parallel, n / 2));
  run_slices(executor, n, chunks, [&](std::size_t begin, std::size_t end) {
    ViewRater::Scratch scratch;
    for (std::size_t j = begin; j < end; ++j) {
      if ((j & 63) == 0) stop_if_requested(ctx.request.stop);
      f(j, scratch);
    }
  });
}

// Pass 1 (§6.4): the candidates (orientations with a utility) of the positions `which` picks,
// one list per pick, kept in pick order, so the result does not depend on the thread count.
std::vector<PositionRating> rate_positions(const PlanContext& ctx,
                                           const std::vector<Eigen::Vector2d>& positions,
                                           const std::vector<std::size_t>& which,
                                           std::size_t& evaluated) {
  std::vector<PositionRating> out(which.size());
  for_positions(ctx, which.size(), [&](std::size_t j, ViewRater::Scratch& scratch) {
    ctx.rater.rate_position(positions[which[j]], out[j], scratch);
  });
  evaluated += which.size() * ctx.rater.orientations().size();
  return out;
}

// Pass 2 (§6.5–6.7): inverse kinematics, movement costs and the object set of one candidate;
// nullopt if it cannot be reached or stood at, or has no object set.
std::optional<Rated> rate_candidate(const PlanContext& ctx, const Candidate& cand, double u_max) {
  const NbvParameters& p = ctx.p;
  const auto& current = ctx.request.current;
  if (cand.total <= 0) return std::nullopt;
  const geometry::Pose view(Eigen::Vector3d(cand.xy.x(), cand.xy.y(), p.robot.head_height_m),
                            cand.q);
  const auto config = robot::inverse_kinematics(p.robot, view, current);
  if (!config || !free_to_stand(ctx, config->x, config->y)) return std::nullopt;
  robot::InverseCosts costs =
      robot::movement_costs(p.robot, current, *config, p.sigma_m, p.w_pan, p.w_tilt);
  const double movement =
      p.w_base * costs.base_translation + costs.ptu + p.w_rot * costs.base_rotation;
  SubsetChoice choice =
      choose_object_set(ctx.cloud.types, cand.utility, ctx.tau, u_max, movement, p);
  if (choice.chosen.empty()) return std::nullopt;
  return Rated{cand, *config, costs, std::move(choice)};
}

// Only views whose searched set reaches the minimum utility compete (§6.11): a cheap view that
// sees next to nothing must not hide a worthwhile one.
bool reaches_minimum(const Rated& r, double min_utility) {
  double chosen_utility = 0.0;
  for (auto i : r.choice.chosen) chosen_utility += r.cand.utility[i];
  return chosen_utility >= min_utility;
}

// An upper bound of the rating of every view at a camera position within `radius` of xy (§6.7's
// reward with U(S) ≤ the utility bound, i_rec ≤ 1, i_R ≤ 1, P ≤ min(ω_pan, ω_tilt), and i_B for
// the shortest drive the base can make: it stands within max_base_distance_from_view of the
// camera position).
double movement_bound(const PlanContext& ctx, const Eigen::Vector2d& xy, double radius) {
  const NbvParameters& p = ctx.p;
  const auto& c = ctx.request.current;
  const double reach = ctx.base_reach + radius;
  const double drive = std::max(0.0, std::hypot(xy.x() - c.x, xy.y() - c.y) - reach);
  const double i_b = std::exp(-drive * drive / (2.0 * p.sigma_m * p.sigma_m));
  return p.w_base * i_b + std::max(0.0, std::min(p.w_pan, p.w_tilt)) + p.w_rot;
}

double rating_bound(const PlanContext& ctx, const Eigen::Vector2d& xy, double radius,
                    double utility_bound, double u_max) {
  const NbvParameters& p = ctx.p;
  const double u = u_max > 0 ? p.w_utility * utility_bound / u_max : 0.0;
  return ((u + movement_bound(ctx, xy, radius) + p.w_recog) / p.normalizer()) * (1.0 + 1e-9) +
         1e-12;
}

// The utility a view at xy needs for its rating bound to reach `bar`: a view with less has a
// rating bound below it (rating_bound solved for the utility, less a margin far above
// rounding); −∞ when every utility may reach it.
double utility_needed(const PlanContext& ctx, const Eigen::Vector2d& xy, double bar, double u_max) {
  const NbvParameters& p = ctx.p;
  constexpr double kAny = -std::numeric_limits<double>::infinity();
  if (!std::isfinite(bar) || !(u_max > 0) || !(p.w_utility > 0)) return kAny;
  const double rest =
      (bar - 1e-12) / (1.0 + 1e-9) * p.normalizer() - movement_bound(ctx, xy, 0.0) - p.w_recog;
  const double u = rest * u_max / p.w_utility;
  return u - 1e-9 * std::abs(u) - 1e-12;
}

// What one step of the refinement finds among its candidate views: whether any has a utility,
// U_max, and the best by rating, first in candidate order on a tie (grid positions in order,
// each position's orientations in order, then the previous best rated again).
struct StepOutcome {
  bool any_candidate = false;
  double u_max = 0.0;
  std::optional<Rated> best;
  std::pair<std::size_t, std::size_t> best_rank{0, 0};  // (position, orientation), for ties
  bool below_minimum = false;  // a reachable view was passed over for min_utility
  std::vector<Candidate> extras;

  void offer(const PlanContext& ctx, const Candidate& cand,
             std::pair<std::size_t, std::size_t> rank) {
    auto r = rate_candidate(ctx, cand, u_max);
    if (!r) return;
    if (!reaches_minimum(*r, ctx.p.min_utility)) {
      below_minimum = true;
      return;
    }
    if (!best || r->choice.rating > best->choice.rating ||
        (r->choice.rating == best->choice.rating && rank < best_rank)) {
      best = std::move(r);
      best_rank = rank;
    }
  }
  // Every candidate of grid position i.
  void offer_position(const PlanContext& ctx, const PositionRating& rated, std::size_t i) {
    for (std::size_t k = 0; k < rated.size(); ++k)
      offer(ctx, ctx.rater.candidate(rated, k), rank(rated, i, k));
  }
  // A candidate's rank: its grid position, then its orientation (a position rated for some of its
  // orientations ranks them as a position rated for all).
  static std::pair<std::size_t, std::size_t> rank(const PositionRating& rated, std::size_t i,
                                                  std::size_t k) {
    return {i, static_cast<std::size_t>(rated.orientations[k])};
  }
  // The candidates of the grid positions `which` (into `rated`) that can still win, positions
  // by their best rating bound first: a candidate whose bound (its own utility, the best
  // movement terms its position allows) is below the best so far is not rated (no inverse
  // kinematics). The same outcome as offering every one: ties go by rank, not by the order of
  // offers, and a skipped candidate could not have reached the best.
  void offer_bounded(const PlanContext& ctx, const std::vector<PositionRating>& rated,
                     const std::vector<std::size_t>& which) {
    const auto bound = [&](const PositionRating& r, double total) {
      return rating_bound(ctx, r.xy, 0.0, total, u_max);
    };
    std::vector<std::pair<double, std::size_t>> order;  // (the position's best bound, position)
    for (std::size_t i : which) {
      if (rated[i].empty()) continue;
      const double top = *std::max_element(rated[i].totals.begin(), rated[i].totals.end());
      order.emplace_back(bound(rated[i], top), i);
    }
    std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    for (const auto& [top, i] : order) {
      if (best && top < best->choice.rating) break;
      const PositionRating& r = rated[i];
      for (std::size_t k = 0; k < r.size(); ++k)
        if (!best || !(bound(r, r.totals[k]) < best->choice.rating))
          offer(ctx, ctx.rater.candidate(r, k), rank(r, i, k));
    }
  }
};

// The extra views and the previous best rated again: they always count towards U_max.
void rate_fixed_views(const PlanContext& ctx, const std::optional<Rated>& previous,
                      std::optional<Candidate>& again, StepOutcome& out) {
  if (previous) {  // the previous best competes again, rated as it is now
    Candidate c = ctx.rater.rate_view(previous->cand.xy, previous->cand.q);
    c.orientation = previous->cand.orientation;
    if (c.total > 0) again = std::move(c);
  }
  for (const auto& extra : ctx.request.extra_views)
    out.extras.push_back(ctx.rater.rate_view(extra.position.head<2>(), extra.orientation));
  if (again) out.u_max = std::max(out.u_max, again->total);
  for (const auto& c : out.extras) out.u_max = std::max(out.u_max, c.total);
  out.any_candidate = again.has_value();
}

// Every position rated (NbvRequest::exhaustive, the baseline of the bounded step).
StepOutcome rate_step_exhaustive(const PlanContext& ctx,
                                 const std::vector<Eigen::Vector2d>& positions,
                                 const std::optional<Rated>& previous, std::size_t& evaluated) {
  StepOutcome out;
  std::optional<Candidate> again;
  rate_fixed_views(ctx, previous, again, out);
  std::vector<std::size_t> all(positions.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  const auto rated = rate_positions(ctx, positions, all, evaluated);
  for (const auto& r : rated) {
    out.any_candidate = out.any_candidate || !r.empty();
    for (double total : r.totals) out.u_max = std::max(out.u_max, total);
  }
  for (std::size_t i = 0; i < rated.size(); ++i) out.offer_position(ctx, rated[i], i);
  if (again) out.offer(ctx, *again, {positions.size(), 0});
  return out;
}

// The side of the bounded step's cells of positions, in hexagon radii (BoundedStep).
constexpr double kCellHexRadii = 3.0;

struct PositionCell {
  Eigen::Vector2d centre;
  double radius;
  std::vector<std::size_t> positions;
  bool rated = false;
  std::vector<int> near;  // the groups that may add to a utility here (ViewRater::utility_bound)
};

std::vector<PositionCell> position_cells(const std::vector<Eigen::Vector2d>& positions, double side,
                                         std::vector<std::size_t>& cell_of) {
  std::map<std::pair<long long, long long>, std::size_t> index;
  std::vector<PositionCell> cells;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const auto key = std::pair{static_cast<long long>(std::floor(positions[i].x() / side)),
                               static_cast<long long>(std::floor(positions[i].y() / side))};
    auto [it, inserted] = index.emplace(key, cells.size());
    if (inserted) {
      const Eigen::Vector2d centre((key.first + 0.5) * side, (key.second + 0.5) * side);
      cells.push_back(PositionCell{centre, side * std::sqrt(0.5) + 1e-9, {}, false, {}});
    }
    cells[it->second].positions.push_back(i);
    cell_of[i] = it->second;
  }
  return cells;
}

// What the bounded step knows of a grid position: nothing yet, a bound of each orientation's
// utility there (ViewRater::orientation_bound, tighten_bound), or a rating of the orientations
// whose bound says they matter.
enum class PositionState : std::uint8_t { Unseen, Bounded, Rated };

// The bounded step: the same outcome as rating every position, from fewer. The positions are
// grouped in square cells (side kCellHexRadii × the step's hexagon radius) with one bound for
// all of a cell's positions; cells are taken best bound first, in batches, and each position of
// a batch is bounded on its own, per orientation, coarse then fine, and rated for the
// orientations whose bound exceeds what the batch needs (each position is handled by one task
// and each batch's bar is fixed before it starts, so nothing depends on the thread count).
// Stage 1 finds U_max: cells by their utility bounds until none can raise it, a batch needing
// more than U_max as it started; stage 2 the best view: what is rated competes, then what stage
// 1 left unrated (positions and orientations), then the cells, by their rating bounds until
// none can beat the best, a batch needing what beats the best as it started.
class BoundedStep {
 public:
  BoundedStep(const PlanContext& ctx, const std::vector<Eigen::Vector2d>& positions,
              double hex_radius, std::size_t& evaluated)
      : ctx_(ctx),
        positions_(positions),
        evaluated_(evaluated),
        cell_of_(positions.size()),
        cells_(position_cells(positions, kCellHexRadii * hex_radius, cell_of_)),
        utility_bound_(cells_.size()),
        rated_(positions.size()),
        bound_(positions.size(), 0.0),
        unrated_(positions.size(), kNone),
        views_(positions.size(), 0),
        state_(positions.size(), PositionState::Unseen) {
    for_slices(ctx, cells_.size(), [&](std::size_t c) {
      utility_bound_[c] =
          ctx.rater.utility_bound(cells_[c].centre, cells_[c].radius, &cells_[c].near);
    });
  }

  StepOutcome run(const std::optional<Rated>& previous) {
    std::optional<Candidate> again;
    rate_fixed_views(ctx_, previous, again, out_);
    find_u_max();
    if (!out_.any_candidate) return std::move(out_);
    if (again) out_.offer(ctx_, *again, {positions_.size(), 0});
    offer_rated();
    offer_unrated();
    offer_cells();
    return std::move(out_);
  }

 private:
  static constexpr double kNone = -std::numeric_limits<double>::infinity();
  // Cells rated together: 8, and in the search for U_max twice as many in each next batch up to
  // 64. U_max is mostly found in the first batches, so larger ones later rate few cells more (on
  // every bench_nbv row the same cells) in fewer hand-offs to the executor: 15 x 400 188 -> 179
  // ms, the lab's 52 -> 51 ms. While no candidate is known (the first step: no previous best),
  // one cell, then twice as many up to 8, since such a batch rates every orientation of its
  // positions (8 cells rated 11,718 views of 12,588 on the original's 15 x 400: 57.8 -> 55.9
  // ms). Positions that stage 1 left unrated go in batches of 32.
  static constexpr std::size_t kCellsPerBatch = 8, kMaxCellsPerBatch = 64, kPositionsPerBatch = 32;

  // Stage 1. A cell whose utility bound is at most U_max cannot raise it (one whose bound is the
  // bare margin sees nothing at all), nor can an orientation whose own bound is. U_max may come
  // from an extra view alone: then whether the grid has a candidate at all is found by rating
  // on until one has.
  void find_u_max() {
    const auto order = best_first(utility_bound_);
    const auto can_raise = [&](std::size_t c) {
      return utility_bound_[c] > 1e-12 && (utility_bound_[c] > out_.u_max || !out_.any_candidate);
    };
    std::size_t batch_cells = kCellsPerBatch, blind_cells = 1;
    for (std::size_t next = 0; next < order.size() && can_raise(order[next]);) {
      // Before any candidate is known a batch rates every orientation of its positions: one
      // cell, whose best gives the next batch its bar (then 2, 4, … up to kCellsPerBatch while
      // none has a candidate).
      const bool blind = !out_.any_candidate;
      const std::size_t size = blind ? blind_cells : batch_cells;
      std::vector<std::size_t> group;
      for (; next < order.size() && group.size() < size && can_raise(order[next]); ++next)
        group.push_back(order[next]);
      const double need = blind ? kNone : out_.u_max;
      rate(positions_of(group), [need](const Eigen::Vector2d&) { return need; });
      if (blind)
        blind_cells = std::min(2 * blind_cells, kCellsPerBatch);
      else
        batch_cells = std::min(2 * batch_cells, kMaxCellsPerBatch);
    }
  }

  // Stage 2: every position stage 1 rated competes.
  void offer_rated() {
    std::vector<std::size_t> rated;
    for (std::size_t i = 0; i < positions_.size(); ++i)
      if (state_[i] == PositionState::Rated) rated.push_back(i);
    out_.offer_bounded(ctx_, rated_, rated);
  }

  // What stage 1 left unrated — positions it only bounded, orientations of rated positions whose
  // bound was below its bar — by their rating bounds, while one may win.
  void offer_unrated() {
    std::vector<std::size_t> left;
    std::vector<double> bar;
    for (std::size_t i = 0; i < positions_.size(); ++i) {
      const double u = state_[i] == PositionState::Bounded ? bound_[i]
                       : state_[i] == PositionState::Rated ? unrated_[i]
                                                           : kNone;
      if (u == kNone) continue;
      left.push_back(i);
      bar.push_back(rating_bound(ctx_, positions_[i], 0.0, u, out_.u_max));
    }
    const auto order = best_first(bar);
    const auto may_win = [&](std::size_t k) { return !(bar[k] < best_rating()); };
    for (std::size_t next = 0; next < order.size() && may_win(order[next]);) {
      std::vector<std::size_t> batch;
      for (; next < order.size() && batch.size() < kPositionsPerBatch && may_win(order[next]);
           ++next)
        batch.push_back(left[order[next]]);
      rate_and_offer(batch);
    }
  }

  // The cells stage 1 left, by their rating bounds, while one may win.
  void offer_cells() {
    std::vector<double> bar(cells_.size(), kNone);
    for (std::size_t c = 0; c < cells_.size(); ++c)
      if (utility_bound_[c] > 1e-12)
        bar[c] =
            rating_bound(ctx_, cells_[c].centre, cells_[c].radius, utility_bound_[c], out_.u_max);
    const auto order = best_first(bar);
    const auto may_win = [&](std::size_t c) {
      return bar[c] != kNone && !(bar[c] < best_rating());
    };
    for (std::size_t next = 0; next < order.size() && may_win(order[next]);) {
      std::vector<std::size_t> group;
      for (; next < order.size() && group.size() < kCellsPerBatch && may_win(order[next]); ++next)
        if (!cells_[order[next]].rated) group.push_back(order[next]);
      rate_and_offer(positions_of(group));
    }
  }

  // Rates what of `batch` may beat the best so far and offers it (a position rated in stage 1
  // again, for the orientations stage 1 left). Nothing rated in stage 2 can raise U_max: a cell
  // left by stage 1 has a utility bound of at most U_max, and so has an orientation it left.
  void rate_and_offer(const std::vector<std::size_t>& batch) {
    const double u_max = out_.u_max, bar = best_rating();
    const PlanContext& ctx = ctx_;
    rate(batch, [&ctx, u_max, bar](const Eigen::Vector2d& xy) {
      return utility_needed(ctx, xy, bar, u_max);
    });
    ASR_ASSERT(out_.u_max == u_max, "a position rated for its rating bound raised U_max");
    out_.offer_bounded(ctx_, rated_, batch);
  }

  // Bounds the positions of `batch` and rates each for the orientations whose bound exceeds
  // need(xy), on the request's executor (each position by one task); then their ratings count
  // towards U_max.
  template <class Need>
  void rate(const std::vector<std::size_t>& batch, const Need& need) {
    for_positions(ctx_, batch.size(), [&](std::size_t j, ViewRater::Scratch& scratch) {
      bound_or_rate(batch[j], need(positions_[batch[j]]), scratch);
    });
    for (std::size_t i : batch) {
      if (state_[i] != PositionState::Rated) continue;
      evaluated_ += views_[i];
      for (double total : rated_[i].totals) out_.u_max = std::max(out_.u_max, total);
      out_.any_candidate = out_.any_candidate || !rated_[i].empty();
    }
  }

  // Position i: the coarse bound of each orientation, the fine one while the best exceeds
  // `need`, and the rating of the orientations whose bound does. Bounds once more if called
  // again (a position's bounds are not kept, only their maximum).
  void bound_or_rate(std::size_t i, double need, ViewRater::Scratch& scratch) {
    const Eigen::Vector2d& xy = positions_[i];
    views_[i] = 0;
    if (!ctx_.rater.bounds_orientations()) {  // no bound: every orientation is rated
      rate_at(i, nullptr, scratch);
      return;
    }
    double best = ctx_.rater.orientation_bound(xy, scratch, &cells_[cell_of_[i]].near);
    if (best > need) best = ctx_.rater.tighten_bound(xy, scratch, need);
    bound_[i] = state_[i] == PositionState::Bounded ? std::min(bound_[i], best) : best;
    if (state_[i] != PositionState::Rated) state_[i] = PositionState::Bounded;
    if (!(best > need)) return;
    rate_at(i, &scratch.live, scratch);
    unrated_[i] = kNone;
    for (std::size_t k = 0; k < scratch.live.size(); ++k)
      if (!scratch.live[k]) unrated_[i] = std::max(unrated_[i], scratch.bound[k]);
  }

  void rate_at(std::size_t i, const std::vector<char>* live, ViewRater::Scratch& scratch) {
    ctx_.rater.rate_position(positions_[i], rated_[i], scratch, live);
    views_[i] = live ? static_cast<std::size_t>(std::count(live->begin(), live->end(), 1))
                     : ctx_.rater.orientations().size();
    unrated_[i] = kNone;
    state_[i] = PositionState::Rated;
  }

  std::vector<std::size_t> positions_of(const std::vector<std::size_t>& cells) {
    std::vector<std::size_t> batch;
    for (std::size_t c : cells) {
      batch.insert(batch.end(), cells_[c].positions.begin(), cells_[c].positions.end());
      cells_[c].rated = true;
    }
    return batch;
  }

  double best_rating() const { return out_.best ? out_.best->choice.rating : kNone; }

  // Indices of `key`, largest first (ties in index order).
  static std::vector<std::size_t> best_first(const std::vector<double>& key) {
    std::vector<std::size_t> order(key.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return key[a] > key[b]; });
    return order;
  }

  const PlanContext& ctx_;
  const std::vector<Eigen::Vector2d>& positions_;
  std::size_t& evaluated_;
  std::vector<std::size_t> cell_of_;  // per position
  std::vector<PositionCell> cells_;
  std::vector<double> utility_bound_;  // per cell
  // Per position: its rating where Rated (of the orientations whose bound mattered), else empty;
  // the best bound of its orientations once bounded; where Rated, the best bound of the
  // orientations it left unrated (kNone: none); the views rated.
  std::vector<PositionRating> rated_;
  std::vector<double> bound_, unrated_;
  std::vector<std::size_t> views_;
  std::vector<PositionState> state_;
  StepOutcome out_;
};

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
    const auto positions = step_positions(ctx, a, r, half_extent, first);
    StepOutcome o =
        ctx.request.exhaustive
            ? rate_step_exhaustive(ctx, positions, previous, result.candidates_evaluated)
            : BoundedStep(ctx, positions, r, result.candidates_evaluated).run(previous);
    if (!o.any_candidate) {
      if (first) result.status = NbvStatus::NoViewWithUtility;
      break;
    }
    result.extra_ratings.assign(o.extras.size(), 0.0);
    for (std::size_t i = 0; i < o.extras.size(); ++i) {
      if (auto e = rate_candidate(ctx, o.extras[i], o.u_max))
        result.extra_ratings[i] = e->choice.rating;
    }
    if (!o.best) {
      if (first)
        result.status =
            o.below_minimum ? NbvStatus::UtilityBelowMinimum : NbvStatus::NoReachableView;
      break;
    }
    result.utility_max = o.u_max;
    const bool converged =
        previous && std::abs(o.best->choice.rating - previous->choice.rating) < p.rating_epsilon;
    previous = std::move(o.best);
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
  const TypedPredictions cloud = active_predictions(request);
  result.predictions_used = cloud.predictions().size();
  if (cloud.predictions().empty()) return not_found(result, NbvStatus::NoActivePredictions);
  auto orientations = OrientationTable::shared(p, request.stop);
  if (orientations->orientations().empty())
    return not_found(result, NbvStatus::NoOrientationWithinTiltLimits);
  const ViewRater rater(cloud, std::move(orientations), p, request.stop, request.executor);
  const Eigen::Vector2d a0 = robot::view_pose(p.robot, request.current).position.head<2>();
  const auto area = search_area(cloud.predictions(), p.frustum.fcp_m, request.cost_grid, a0);
  if (!area) return not_found(result, NbvStatus::PredictionsOutsideMap);
  std::vector<double> tau;
  for (const auto& t : cloud.types) tau.push_back(tau_of(p, t));
  const PlanContext ctx{
      request, p, cloud, rater, std::move(tau), *area, robot::max_base_distance_from_view(p.robot)};
  const auto best = refine(ctx, a0, result);
  if (!best) return result;
  return describe(ctx, *best, std::move(result));
}

}  // namespace asr::nbv
