#include "engine/nbv/view_rating.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>
#include <string_view>
#include <tuple>
#include <unordered_map>

#include "engine/common/check.hpp"
#include "engine/geometry/kernel.hpp"

namespace asr::nbv {

using geometry::angle_between;
using geometry::kernel;
using geometry::kPi;

ViewGeometry view_geometry(const geometry::Pose& view, const NbvParameters& p) {
  const Eigen::Matrix3d R = view.orientation.toRotationMatrix();
  return ViewGeometry{view.position,
                      R,
                      R.col(0),
                      robot::left_camera_pose(p.robot, view).position,
                      robot::right_camera_pose(p.robot, view).position,
                      geometry::FrustumPlanes(p.frustum)};
}

bool in_view(const ViewGeometry& g, const NbvPrediction& pr, const NbvParameters& p,
             double margin_m) {
  const Eigen::Vector3d centre = pr.position + pr.box_offset;
  const Eigen::Matrix3d box = g.R.transpose() * pr.box_half_axes;
  auto inside = [&](const Eigen::Vector3d& camera) {
    return g.planes.room(g.R.transpose() * (centre - camera), box) >= margin_m;
  };
  return seen_by(p.frustum_mode, inside(g.left), inside(g.right));
}

double utility(const ViewGeometry& g, const NbvPrediction& pr, const NbvParameters& p) {
  const Eigen::Vector3d d = pr.position - g.centre;
  const double ua = kernel(angle_between(g.axis, d), p.ua_cone_rad());
  if (ua <= 0) return 0.0;
  const double best_depth = (p.frustum.ncp_m + p.frustum.fcp_m) / 2;
  const double ud = geometry::DistanceKernel((p.frustum.fcp_m - p.frustum.ncp_m) /
                                             2)(std::abs(g.axis.dot(d) - best_depth));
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

TypedPredictions with_types(std::vector<NbvPrediction> predictions) {
  TypedPredictions out;
  out.owned_ = std::move(predictions);
  out.index_types();
  return out;
}

TypedPredictions with_types_of(const std::vector<NbvPrediction>& predictions) {
  TypedPredictions out;
  out.borrowed_ = &predictions;
  out.index_types();
  return out;
}

void TypedPredictions::index_types() {
  // The distinct types first (a cloud holds thousands of predictions of a few types), then each
  // prediction's index among them sorted.
  std::unordered_map<std::string_view, std::size_t> index;
  for (const auto& pr : predictions()) index.emplace(pr.type, 0);
  for (const auto& [type, i] : index) types.emplace_back(type);
  std::sort(types.begin(), types.end());
  for (std::size_t i = 0; i < types.size(); ++i) index[types[i]] = i;
  type_of.reserve(predictions().size());
  for (const auto& pr : predictions()) type_of.push_back(index.find(pr.type)->second);
}

PointIndex::PointIndex(std::vector<Eigen::Vector3d> points, double cell) : cell_(cell) {
  std::vector<std::pair<std::uint64_t, int>> keyed(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    keyed[i] = {pack(cell_of(points[i].x()), cell_of(points[i].y())), static_cast<int>(i)};
  std::sort(keyed.begin(), keyed.end());
  std::size_t cells = 0;
  for (std::size_t j = 0; j < keyed.size(); ++j) {
    if (j == 0 || keyed[j].first != keyed[j - 1].first) ++cells;
    points_.push_back(points[static_cast<std::size_t>(keyed[j].second)]);
    ids_.push_back(keyed[j].second);
  }
  if (cells == 0) return;
  const std::size_t size = std::bit_ceil(std::max<std::size_t>(16, 2 * cells));
  slots_.assign(size, Slot{});
  shift_ = 64 - std::countr_zero(size);
  for (std::size_t j = 0; j < keyed.size();) {
    std::size_t next = j + 1;
    while (next < keyed.size() && keyed[next].first == keyed[j].first) ++next;
    const std::uint64_t key = keyed[j].first;
    for (std::size_t i = (key * 0x9E3779B97F4A7C15ull) >> shift_;; i = (i + 1) & (size - 1)) {
      if (slots_[i].end == 0) {
        Slot slot{key, j, next, points_[j], points_[j]};
        for (std::size_t k = j; k < next; ++k) {
          slot.lo = slot.lo.cwiseMin(points_[k]);
          slot.hi = slot.hi.cwiseMax(points_[k]);
        }
        slots_[i] = slot;
        break;
      }
    }
    j = next;
  }
}

namespace {
std::vector<Eigen::Vector3d> positions_of(const std::vector<NbvPrediction>& predictions) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& pr : predictions) out.push_back(pr.position);
  return out;
}
}  // namespace

namespace {
// The side of the voxels utility_bound groups predictions in, and of orientation_bound's.
constexpr double kBoundVoxelM = 0.1;
constexpr double kFineVoxelM = 0.05;
}  // namespace

ViewRater::ViewRater(const TypedPredictions& cloud, std::shared_ptr<const OrientationTable> table,
                     const NbvParameters& p, const std::stop_token& stop, Executor* executor)
    : cloud_(cloud),
      p_(p),
      table_(std::move(table)),
      cone_(p.ua_cone_rad()),
      cos_cone_(std::cos(cone_)),
      // A prediction a view rates lies within the u_a cone (depth ≥ dist·cos(cone)) and before
      // the far plane (depth < fcp): within fcp / cos(cone) of the camera (the cone is below 90°;
      // 1e-9 m for rounding). The index's cells are half as large, so that a query reads 5 × 5
      // cells however wide the field of view (3 × 3 larger ones held twice the points outside the
      // reach: the lab's 15 × 400 57 -> 53 ms).
      reach_((p.frustum.fcp_m + 1e-9) / cos_cone_ + 1e-9),
      // A prediction an orientation rates has depth in (ncp, fcp) and lies within the cone
      // (off the axis by less than depth·tan(cone) ≤ fcp·tan(cone)): within this of the point at
      // the best depth along the axis (1e-6 m far above rounding).
      view_radius_(
          std::hypot((p.frustum.fcp_m - p.frustum.ncp_m) / 2, p.frustum.fcp_m * std::tan(cone_)) +
          1e-6),
      best_depth_((p.frustum.ncp_m + p.frustum.fcp_m) / 2),
      depth_range_((p.frustum.fcp_m - p.frustum.ncp_m) / 2),
      half_baseline_(p.robot.stereo_baseline_m / 2),
      cos_normal_(std::cos(p.normal_angle_rad)),
      ua_kernel_(cone_),
      un_kernel_(p.normal_angle_rad),
      ud_kernel_(depth_range_),
      planes_(p.frustum),
      index_(positions_of(cloud.predictions()), std::max(0.25, reach_ / 2)) {
  ASR_ASSERT(table_->cone() == cone_, "an orientation table built for another cone");
  cos_cell_ = std::cos(table_->cell_radius());
  sin_cell_ = std::sin(table_->cell_radius());
  sin_cone_ = std::sin(cone_);
  for (std::size_t k = 0; k < table_->orientations().size(); ++k) axes_.push_back(table_->axis(k));
  build_prefilters();
  const auto index_of = [](const std::vector<BoundGroup>& groups, double cell) {
    std::vector<Eigen::Vector3d> centres;
    for (const auto& g : groups) centres.push_back(g.centre);
    return PointIndex(std::move(centres), cell);
  };
  // The coarse groups, the fine ones (each with its index) and the widened tables side by side.
  (executor ? *executor : inline_executor()).run(3, [&](std::size_t part) {
    if (part == 0) {
      groups_ = voxel_groups(kBoundVoxelM);
      group_index_ = index_of(groups_, std::max(0.25, reach_));
    } else if (part == 1) {
      fine_groups_ = voxel_groups(kFineVoxelM);
      fine_index_ = index_of(fine_groups_, std::max(0.25, reach_ / 2));
    } else {
      for (std::size_t t = 0; t < kWidenRad.size(); ++t) {
        widened_[t] = OrientationTable::shared_widened(p, kWidenRad[t], stop);
        sin_widen_[t] = std::sin(kWidenRad[t]);
      }
    }
  });
  for (const auto& table : widened_)
    bounds_orientations_ = bounds_orientations_ && table->lists_cells();
}

void ViewRater::build_prefilters() {
  std::size_t lines = 0;
  for (const auto& pr : cloud_.predictions()) lines += pr.lines.size();
  reversed_lines_.reserve(lines);
  line_cells_.reserve(lines);
  line_offsets_.reserve(cloud_.predictions().size() + 1);
  prefilters_.reserve(cloud_.predictions().size());
  line_offsets_.push_back(0);
  for (const auto& pr : cloud_.predictions()) {
    const std::size_t begin = reversed_lines_.size();
    for (std::size_t l = 0; l < pr.lines.size(); ++l) {
      if (!pr.active[l]) continue;
      reversed_lines_.push_back(-pr.lines[l]);
      line_cells_.push_back(table_->direction_cell(pr.lines[l]));
    }
    line_offsets_.push_back(reversed_lines_.size());
    // The cone around the lines' mean: by the triangle inequality, a direction farther than the
    // normal angle + the cone's radius from the mean is farther than the normal angle from every
    // line (1e-9 rad far above the rounding of the dot product).
    Prefilter pf;
    pf.has_box = !pr.box_half_axes.isZero(0.0);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t l = begin; l < reversed_lines_.size(); ++l) sum += reversed_lines_[l];
    if (begin < reversed_lines_.size() && sum.norm() > 1e-6) {
      pf.line_axis = sum.normalized();
      // The line farthest from the axis by cosine (unit lines: the largest angle, up to rounding
      // far below the margin), its angle computed once.
      std::size_t farthest = begin;
      for (std::size_t l = begin; l < reversed_lines_.size(); ++l)
        if (pf.line_axis.dot(reversed_lines_[l]) < pf.line_axis.dot(reversed_lines_[farthest]))
          farthest = l;
      const double radius = angle_between(pf.line_axis, reversed_lines_[farthest]);
      pf.line_cos_limit = std::cos(std::min(kPi, p_.normal_angle_rad + radius + 1e-9));
    } else if (begin < reversed_lines_.size()) {
      pf.line_cos_limit = -2.0;  // lines in all directions: never ruled out
    }
    prefilters_.push_back(pf);
  }
}

std::vector<ViewRater::BoundGroup> ViewRater::voxel_groups(double side) const {
  // Voxels of predictions in key order, each one's members in index order; within each, the
  // active lines as cube-map cell centres (line_cells_), in cell order.
  const auto& preds = cloud_.predictions();
  using Key = std::tuple<long long, long long, long long>;
  std::vector<std::pair<Key, std::size_t>> keyed(preds.size());
  for (std::size_t i = 0; i < preds.size(); ++i) {
    const Eigen::Vector3d& x = preds[i].position;
    keyed[i] = {Key{static_cast<long long>(std::floor(x.x() / side)),
                    static_cast<long long>(std::floor(x.y() / side)),
                    static_cast<long long>(std::floor(x.z() / side))},
                i};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<BoundGroup> groups;
  std::vector<std::size_t> members, cells;
  for (std::size_t first = 0; first < keyed.size();) {
    members.clear();
    std::size_t next = first;
    for (; next < keyed.size() && keyed[next].first == keyed[first].first; ++next)
      members.push_back(keyed[next].second);
    first = next;
    BoundGroup g;
    // The centre of the members' bounding box (a voxel's cloud is often flat: the radius about
    // it is smaller than about the voxel's centre).
    Eigen::Vector3d lo = preds[members.front()].position, hi = lo;
    for (std::size_t i : members) {
      lo = lo.cwiseMin(preds[i].position);
      hi = hi.cwiseMax(preds[i].position);
    }
    g.centre = (lo + hi) / 2;
    g.count = static_cast<double>(members.size());
    cells.clear();
    for (std::size_t i : members) {
      g.radius = std::max(g.radius, (preds[i].position - g.centre).norm());
      cells.insert(cells.end(), line_cells_.begin() + static_cast<long>(line_offsets_[i]),
                   line_cells_.begin() + static_cast<long>(line_offsets_[i + 1]));
    }
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    for (std::size_t c : cells) g.lines.push_back(table_->cell_centre(c));
    if (g.lines.empty()) continue;  // no active line: u_n = 0 everywhere
    // The cone around the lines' mean beyond which u_n = 0 (group_normal_bound).
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& l : g.lines) sum += l;
    if (sum.norm() > 1e-6) {
      g.line_axis = sum.normalized();
      double radius = 0.0;
      for (const auto& l : g.lines) radius = std::max(radius, angle_between(g.line_axis, l));
      const double far = p_.normal_angle_rad + radius + table_->cell_radius() + 1e-9;
      if (far < kPi) g.cos_far = std::cos(far), g.sin_far = std::sin(far);
    }
    groups.push_back(std::move(g));
  }
  return groups;
}

bool ViewRater::near_predictions(const Eigen::Vector2d& xy) const {
  return index_.any_within(Eigen::Vector3d(xy.x(), xy.y(), p_.robot.head_height_m),
                           p_.frustum.fcp_m);
}

// Inside the frusta of the cameras at ±B/2 along the view y axis (§6.3): the camera frames are
// the view frame shifted along y. `x` is the box centre in the view frame, `box` its half axes.
bool ViewRater::stereo_sees(const Eigen::Vector3d& x, const Eigen::Matrix3d& box) const {
  const Eigen::Vector3d l = x - Eigen::Vector3d(0, half_baseline_, 0),
                        r = x + Eigen::Vector3d(0, half_baseline_, 0);
  return seen_by(p_.frustum_mode, planes_.room(l, box) >= 0, planes_.room(r, box) >= 0);
}

double ViewRater::normal_utility(std::size_t i, const Eigen::Vector3d& dn) const {
  // u_n: the best active line towards the camera.
  double best_dot = -2.0;
  for (std::size_t l = line_offsets_[i]; l < line_offsets_[i + 1]; ++l)
    best_dot = std::max(best_dot, dn.dot(reversed_lines_[l]));
  if (!(best_dot > cos_normal_)) return 0.0;
  return un_kernel_(best_dot);
}

double ViewRater::utility_bound(const Eigen::Vector2d& xy, double radius,
                                std::vector<int>* near) const {
  const Eigen::Vector3d camera(xy.x(), xy.y(), p_.robot.head_height_m);
  double bound = 0.0;
  if (near) near->clear();
  // A group with a member in reach of a camera within `radius` of xy has its centre within
  // reach + the voxel's radius + `radius` (group_bound tests it exactly).
  group_index_.within(camera, reach_ + kBoundVoxelM + radius, [&](int gi) {
    const double b = group_bound(groups_[static_cast<std::size_t>(gi)], camera, radius);
    bound += b;
    if (near && b > 0) near->push_back(gi);
  });
  // Summed in another order than the ratings: a margin far above rounding.
  return bound * (1.0 + 1e-9) + 1e-12;
}

double ViewRater::group_bound(const BoundGroup& g, const Eigen::Vector3d& camera,
                              double radius) const {
  // Every member lies within `spread` of the group's centre as seen from any camera position
  // within `radius` of `camera` (at the same height).
  const double spread = g.radius + radius;
  const Eigen::Vector3d d = g.centre - camera;
  const double dist = d.norm();
  if (dist - spread > reach_) return 0.0;
  // Members lie at distances in [dist − spread, dist + spread]; along an axis within the cone
  // their depth lies in [that·cos(cone), that].
  const double near = std::max(0.0, dist - spread), far = dist + spread;
  const double gap = std::max({0.0, best_depth_ - far, near * cos_cone_ - best_depth_});
  const double ud = ud_kernel_(gap);
  if (ud <= 0) return 0.0;
  // The direction to a member is within asin(spread / dist) of the direction to the centre, and
  // a line within the cube cell's radius of the cell's centre: u_n ≤ f(a − slack) for the angle a
  // of the line nearest the direction to the camera (the kernel falls with the angle), with
  // slack = asin(spread / dist) + the cell's radius, all from cosines and sines (no inverse
  // trigonometry: this runs for every group near every cell of positions).
  double un = 1.0;
  if (dist > spread) {
    const double s = spread / dist;
    un = group_normal_bound(g, -d / dist, s, std::sqrt(1.0 - s * s));
  }
  return g.count * un * ud;
}

double ViewRater::group_normal_bound(const BoundGroup& g, const Eigen::Vector3d& to_camera,
                                     double s, double cs) const {
  // Beyond the cone around the lines widened by α: no line within the normal angle + the slack
  // (by the triangle inequality), u_n = 0 — one dot product instead of one per line. Only while
  // the widened cone's angle stays below π (sin α < sin of the cone's angle beyond π/2).
  if ((g.cos_far >= 0 || s < g.sin_far) &&
      to_camera.dot(g.line_axis) < g.cos_far * cs - g.sin_far * s)
    return 0.0;
  const double cos_slack = cs * cos_cell_ - s * sin_cell_,
               sin_slack = s * cos_cell_ + cs * sin_cell_;
  double c = -1.0;  // cos a
  for (const auto& l : g.lines) c = std::max(c, to_camera.dot(l));
  c = std::min(1.0, c);
  if (!(c < cos_slack)) return 1.0;  // a ≤ slack
  const double sin_a = std::sqrt(std::max(0.0, 1.0 - c * c));
  return un_kernel_(c * cos_slack + sin_a * sin_slack);  // cos(a − slack)
}

template <class F>
void ViewRater::within_view(const PointIndex& index, const Eigen::Vector3d& camera, std::size_t k,
                            double widen, F&& f) const {
  index.within(camera + axes_[k] * best_depth_, view_radius_ + widen, f);
}

void ViewRater::sum_orientation_bounds(const std::vector<BoundGroup>& groups,
                                       const PointIndex& index, double side,
                                       const Eigen::Vector2d& xy, std::vector<double>& acc,
                                       const char* live, const std::vector<int>* near) const {
  const Eigen::Vector3d camera(xy.x(), xy.y(), p_.robot.head_height_m);
  const std::size_t all = table_->orientations().size();
  acc.assign(all, 0.0);
  if (live && static_cast<std::size_t>(std::count(live, live + all, 1)) <= kFewOrientations) {
    // The few orientations one by one: the groups near each one's view, in the index's order,
    // so every sum is the one of the pass over all groups. A group that adds to an orientation's
    // bound has its centre's depth within ρ of (ncp, fcp) and its offset from the axis below
    // fcp·tan(cone) + 2ρ: within view_radius_ + √5·ρ of the view's sphere's centre (a camera
    // inside the group's sphere: within view_radius_ + 3ρ), and ρ ≤ ½·√3·side.
    for (std::size_t k = 0; k < all; ++k) {
      if (!live[k]) continue;
      within_view(index, camera, k, 3 * side, [&](int gi) {
        GroupSight v;
        if (!sight(groups[static_cast<std::size_t>(gi)], camera, v)) return;
        const double b = sight_bound(v, k);
        if (b >= 0) acc[k] += b;
      });
    }
  } else if (near) {  // the groups that may add anything near xy (utility_bound)
    for (int gi : *near)
      add_orientation_bounds(groups[static_cast<std::size_t>(gi)], camera, acc, live);
  } else {
    // A group with a member in reach has its centre within reach + the voxel's diagonal.
    index.within(camera, reach_ + std::sqrt(3.0) * side, [&](int gi) {
      add_orientation_bounds(groups[static_cast<std::size_t>(gi)], camera, acc, live);
    });
  }
  // Summed in another order than the ratings: a margin far above rounding.
  for (double& a : acc) a = a * (1.0 + 1e-9) + 1e-12;
}

double ViewRater::orientation_bound(const Eigen::Vector2d& xy, Scratch& scratch,
                                    const std::vector<int>* near) const {
  sum_orientation_bounds(groups_, group_index_, kBoundVoxelM, xy, scratch.bound, nullptr, near);
  double best = 0.0;
  for (double b : scratch.bound) best = std::max(best, b);
  return best;
}

void ViewRater::flag_live(Scratch& scratch, double need) const {
  scratch.live.resize(scratch.bound.size());
  for (std::size_t k = 0; k < scratch.bound.size(); ++k) scratch.live[k] = scratch.bound[k] > need;
}

double ViewRater::tighten_bound(const Eigen::Vector2d& xy, Scratch& scratch, double need) const {
  flag_live(scratch, need);
  sum_orientation_bounds(fine_groups_, fine_index_, kFineVoxelM, xy, scratch.fine,
                         scratch.live.data(), nullptr);
  double best = 0.0;
  for (std::size_t k = 0; k < scratch.bound.size(); ++k) {
    if (scratch.live[k]) scratch.bound[k] = std::min(scratch.bound[k], scratch.fine[k]);
    best = std::max(best, scratch.bound[k]);
  }
  flag_live(scratch, need);
  return best;
}

bool ViewRater::sight(const BoundGroup& g, const Eigen::Vector3d& camera, GroupSight& v) const {
  v.d = g.centre - camera;
  v.dist = v.d.norm();
  v.rho = g.radius;
  // Beyond the reach, or nearer than ncp along every axis (u_d = 0).
  if (v.dist - v.rho > reach_ || v.dist + v.rho < best_depth_ - depth_range_) return false;
  v.around = !(v.dist > v.rho);
  if (v.around) {  // the camera within the group's sphere: any direction, u_a ≤ 1
    v.weight = g.count;
    return true;
  }
  // The members' directions lie within α of the centre's, sin α = s.
  v.s = v.rho / v.dist;
  v.cs = std::sqrt(1.0 - v.s * v.s);
  v.dn = v.d / v.dist;
  v.weight = g.count * group_normal_bound(g, -v.dn, v.s, v.cs);
  // u_a ≤ f(θ − α) for an axis at θ from the centre's direction: 0 beyond the cone + α (a margin
  // of 1e-12 on the cosine, far above rounding).
  v.cos_limit = cos_cone_ * v.cs - sin_cone_ * v.s - 1e-12;
  return v.weight > 0;
}

inline double ViewRater::sight_bound(const GroupSight& v, std::size_t k) const {
  // Each member's depth along an axis is that of the centre ± the radius: u_d's bound.
  const auto with_ud = [&](double weight, double depth) {
    return weight * ud_kernel_(std::max(0.0, std::abs(depth - best_depth_) - v.rho));
  };
  if (v.around) return with_ud(v.weight, axes_[k].dot(v.d));
  const double c = axes_[k].dot(v.dn);
  if (!(c > v.cos_limit)) return -1.0;
  double ua = 1.0;
  if (c < v.cs) {  // θ > α: cos(θ − α)
    ua = ua_kernel_(c * v.cs + std::sqrt(std::max(0.0, 1.0 - c * c)) * v.s);
    if (!(ua > 0)) return -1.0;
  }
  return with_ud(v.weight * ua, c * v.dist);
}

void ViewRater::add_orientation_bounds(const BoundGroup& g, const Eigen::Vector3d& camera,
                                       std::vector<double>& acc, const char* live) const {
  GroupSight v;
  if (!sight(g, camera, v)) return;
  const std::size_t all = acc.size();
  const auto visit = [&](std::size_t k) {
    if (live && !live[k]) return;
    const double b = sight_bound(v, k);
    if (b >= 0) acc[k] += b;
  };
  if (!v.around) {
    for (std::size_t t = 0; t < kWidenRad.size(); ++t) {
      if (v.s <= sin_widen_[t]) {
        for (int k : widened_[t]->within_cone(table_->direction_cell(v.dn)))
          visit(static_cast<std::size_t>(k));
        return;
      }
    }
  }
  for (std::size_t k = 0; k < all; ++k) visit(k);
}

// What prediction i (at offset d from the camera, unit direction dn) adds to the utility of
// orientation k there, or −1 if k does not see it; `un` is i's u_n from the camera, computed by
// the first call that needs it (< 0 until then; 0: no line faces the camera). The tests run
// cheapest first. One formula for the rating of whole positions and of single orientations.
inline double ViewRater::seen_utility(std::size_t k, std::size_t i, const Eigen::Vector3d& d,
                                      const Eigen::Vector3d& dn, double& un) const {
  const OrientationTable::Frame& f = table_->frame(k);
  const Eigen::Vector3d& axis = f.axis;
  const double cos_a = axis.dot(dn);
  if (!(cos_a > cos_cone_)) return -1.0;
  const double depth = axis.dot(d);
  if (!(std::abs(depth - best_depth_) < depth_range_)) return -1.0;  // u_d = 0
  const Eigen::Vector3d &y = f.y, &z = f.z;
  const NbvPrediction& pr = cloud_.predictions()[i];
  if (!prefilters_[i].has_box) {
    const Eigen::Vector3d x(depth, y.dot(d), z.dot(d));
    if (!planes_.stereo_contains(x, half_baseline_, p_.frustum_mode)) return -1.0;
  } else {  // the box centre and half axes in the view frame
    const Eigen::Vector3d db = d + pr.box_offset;
    Eigen::Matrix3d box;
    box.row(0) = axis.transpose() * pr.box_half_axes;
    box.row(1) = y.transpose() * pr.box_half_axes;
    box.row(2) = z.transpose() * pr.box_half_axes;
    if (!stereo_sees(Eigen::Vector3d(axis.dot(db), y.dot(db), z.dot(db)), box)) return -1.0;
  }
  if (un < 0) un = normal_utility(i, dn);
  if (un <= 0) return -1.0;
  const double ua = ua_kernel_(cos_a);
  if (ua <= 0) return -1.0;
  const double ud = ud_kernel_(std::abs(depth - best_depth_));
  if (ud <= 0) return -1.0;
  return ua * ud * un;
}

// Adds prediction i's utility to every orientation at `camera` that sees it, of those `live`
// flags (all without); u_n (over the prediction's lines) is computed once an orientation sees it.
void ViewRater::add_prediction(const Eigen::Vector3d& camera, std::size_t i, Scratch& scratch,
                               const char* live) const {
  const NbvPrediction& pr = cloud_.predictions()[i];
  const Eigen::Vector3d d = pr.position - camera;
  const double dist = d.norm();
  // Every orientation visited has its axis within the cone, so the depth along it lies in
  // [dist·cos(cone), dist]: nearer than ncp for all of them, u_d = 0 (1e-9 m far above
  // rounding). Beyond fcp for all of them is beyond reach_, which the index does not return.
  if (dist < best_depth_ - depth_range_ - 1e-9) return;
  const Eigen::Vector3d dn = d / dist;
  const Prefilter& pf = prefilters_[i];
  if (!(dn.dot(pf.line_axis) > pf.line_cos_limit)) return;  // u_n = 0 from this camera
  double un = -1.0;                                         // not computed yet
  const std::size_t types = cloud_.types.size();
  const OrientationTable& t = *table_;
  for (int k : t.within_cone(t.direction_cell(dn))) {
    if (live && !live[k]) continue;
    const double u = seen_utility(static_cast<std::size_t>(k), i, d, dn, un);
    if (un == 0) return;  // no line faces the camera: no orientation here sees it
    if (u < 0) continue;
    scratch.acc[static_cast<std::size_t>(k) * types + cloud_.type_of[i]] += u;
    scratch.touched[static_cast<std::size_t>(k)] = 1;
  }
}

// Adds to orientation k at `camera` the utility of every prediction it sees: those within
// view_radius_ of the point at the best depth along its axis (a cone of depths in (ncp, fcp)
// lies within it), visited in the order the rating of the whole position visits them (the
// index's order), so every sum is the same.
void ViewRater::add_orientation(const Eigen::Vector3d& camera, std::size_t k,
                                Scratch& scratch) const {
  const std::size_t types = cloud_.types.size();
  within_view(index_, camera, k, 0.0, [&](int id) {
    const auto i = static_cast<std::size_t>(id);
    const Eigen::Vector3d d = cloud_.predictions()[i].position - camera;
    const double dist = d.norm();
    const Eigen::Vector3d dn = d / dist;
    double un = -1.0;
    const double u = seen_utility(k, i, d, dn, un);
    if (u < 0) return;
    scratch.acc[k * types + cloud_.type_of[i]] += u;
    scratch.touched[k] = 1;
  });
}

void ViewRater::rate_position(const Eigen::Vector2d& xy, PositionRating& out, Scratch& scratch,
                              const std::vector<char>* live) const {
  const std::size_t types = cloud_.types.size();
  const std::size_t orientations = table_->orientations().size();
  scratch.acc.assign(orientations * types, 0.0);
  scratch.touched.assign(orientations, 0);
  const Eigen::Vector3d camera(xy.x(), xy.y(), p_.robot.head_height_m);
  const std::size_t flagged =
      live ? static_cast<std::size_t>(std::count(live->begin(), live->end(), 1)) : orientations;
  if (live && flagged <= kFewOrientations) {  // the few orientations one by one
    for (std::size_t k = 0; k < orientations; ++k)
      if ((*live)[k]) add_orientation(camera, k, scratch);
  } else {
    const char* flags = live ? live->data() : nullptr;
    index_.within(camera, reach_, [&](int i) {
      add_prediction(camera, static_cast<std::size_t>(i), scratch, flags);
    });
  }
  out.xy = xy;
  out.types = types;
  out.orientations.clear();
  out.totals.clear();
  out.utilities.clear();
  for (std::size_t k = 0; k < orientations; ++k) {
    if (!scratch.touched[k]) continue;
    const auto begin = scratch.acc.begin() + static_cast<long>(k * types);
    const auto end = begin + static_cast<long>(types);
    double total = 0.0;
    for (auto u = begin; u != end; ++u) total += *u;
    if (!(total > 0)) continue;
    out.orientations.push_back(static_cast<int>(k));
    out.totals.push_back(total);
    out.utilities.insert(out.utilities.end(), begin, end);
  }
}

Candidate ViewRater::candidate(const PositionRating& rating, std::size_t k) const {
  Candidate cand;
  cand.xy = rating.xy;
  cand.orientation = rating.orientations[k];
  cand.q = table_->orientations()[static_cast<std::size_t>(cand.orientation)];
  const auto begin = rating.utilities.begin() + static_cast<long>(k * rating.types);
  cand.utility.assign(begin, begin + static_cast<long>(rating.types));
  cand.total = rating.totals[k];
  return cand;
}

Candidate ViewRater::rate_view(const Eigen::Vector2d& xy, const Eigen::Quaterniond& q) const {
  Candidate cand;
  cand.xy = xy;
  cand.q = q;
  cand.utility.assign(cloud_.types.size(), 0.0);
  const Eigen::Vector3d camera(xy.x(), xy.y(), p_.robot.head_height_m);
  const ViewGeometry g = view_geometry(geometry::Pose(camera, q), p_);
  index_.within(camera, reach_, [&](int i) {
    const auto k = static_cast<std::size_t>(i);
    cand.utility[cloud_.type_of[k]] += utility(g, cloud_.predictions()[k], p_);
  });
  for (double u : cand.utility) cand.total += u;
  return cand;
}

}  // namespace asr::nbv
