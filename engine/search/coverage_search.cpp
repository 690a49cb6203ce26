#include "engine/search/coverage_search.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <queue>

#include "engine/common/error.hpp"

namespace asr::search {

using geometry::Pose;

CoverageSearch::CoverageSearch(CoverageParameters params, nbv::NbvParameters nbv,
                               const scene::CostGrid* grid, const robot::RobotConfiguration& start,
                               std::vector<std::string> types, double z_min, double z_max,
                               std::stop_token stop)
    : params_(std::move(params)), nbv_(std::move(nbv)), types_(std::move(types)), stop_(stop) {
  prepare_types();
  prepare_facing_masks();
  prepare_heights(z_min, z_max);
  if (grid) {
    place_positions_on_map(*grid);
    place_targets_on_map(*grid);
  } else {
    place_around_start(start);
  }
  bucket_targets();
  searched_.assign(target_count() * types_.size(), 0);
  glimpsed_.assign(searched_.size(), 0);
  reopened_.assign(searched_.size(), 0);
  weigh_demonstrated_places();
  collect_candidates();
}

void CoverageSearch::weigh_demonstrated_places() {
  weight_.assign(searched_.size(), 1.0);
  const double w = std::max(1.0, params_.demonstrated_weight);
  if (w == 1.0 || columns_.empty()) return;
  const std::size_t nt = types_.size(), nh = heights_.size();
  const double radius = params_.demonstrated_radius_m;
  for (const auto& [type, places] : params_.demonstrated_by_type) {
    const auto idx = type_indices({type});
    if (idx.empty()) continue;
    // A place closer than a target cell to one already taken widens its ball by less than a
    // cell: it is left out (recordings repeat a place hundreds of times).
    std::vector<Eigen::Vector3d> distinct;
    for (std::size_t n = 0; n < places.size(); ++n) {
      if ((n & 255) == 0) stop_if_requested(stop_);
      const Eigen::Vector3d& p = places[n];
      const bool seen = std::any_of(distinct.begin(), distinct.end(), [&](const auto& d) {
        return (d - p).norm() < params_.target_spacing_m;
      });
      if (!seen) distinct.push_back(p);
    }
    for (const auto& place : distinct) {
      stop_if_requested(stop_);
      for_columns_near(place.head<2>(), radius, [&](std::uint32_t col) {
        for (std::size_t k = 0; k < nh; ++k) {
          const Eigen::Vector3d t(columns_[col].x(), columns_[col].y(), heights_[k]);
          if ((t - place).norm() <= radius) weight_[(col * nh + k) * nt + idx[0]] = w;
        }
      });
    }
  }
}

void CoverageSearch::prepare_types() {
  std::sort(types_.begin(), types_.end());
  types_.erase(std::unique(types_.begin(), types_.end()), types_.end());
  params_.facing_sectors = std::clamp(params_.facing_sectors, 1, 32);
  for (const auto& t : types_) {
    const auto it = params_.margin_by_type.find(t);
    margins_.push_back(it != params_.margin_by_type.end() ? it->second : params_.object_margin_m);
  }
  const double min_margin = margins_.empty() ? params_.object_margin_m
                                             : *std::min_element(margins_.begin(), margins_.end());
  min_margin_ = static_cast<float>(std::max(0.0, min_margin));
  first_look_ = static_cast<int>(std::lround(params_.first_look_weight * params_.facing_sectors));
  reopen_weight_ = std::max(1.0, params_.reopen_weight);
  const double s = params_.target_spacing_m, h = params_.height_step_m;
  slack_ = static_cast<float>(params_.line_look_slack_m >= 0 ? params_.line_look_slack_m
                                                             : 0.5 * std::sqrt(2 * s * s + h * h));
}

namespace {
// Directions to the camera in bins of elevation × azimuth.
constexpr int kElevationBins = 36;  // 5° each, from −90° to 90°
constexpr int kAzimuthBins = 72;    // 5° each

Eigen::Vector3d bin_centre(int e, int a) {
  const double el = geometry::deg_to_rad(-90.0 + (e + 0.5) * 180.0 / kElevationBins);
  const double az = (a + 0.5) * 2.0 * geometry::kPi / kAzimuthBins;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}
}  // namespace

std::uint32_t CoverageSearch::direction_bin(const Eigen::Vector3d& to_camera) {
  const double n = to_camera.norm();
  if (!(n > 0)) return 0;
  const double el = std::asin(std::clamp(to_camera.z() / n, -1.0, 1.0));
  double az = std::atan2(to_camera.y(), to_camera.x());
  if (az < 0) az += 2.0 * geometry::kPi;
  const int e =
      std::clamp(static_cast<int>((el + geometry::kPi / 2) / geometry::kPi * kElevationBins), 0,
                 kElevationBins - 1);
  const int a =
      std::clamp(static_cast<int>(az / (2.0 * geometry::kPi) * kAzimuthBins), 0, kAzimuthBins - 1);
  return static_cast<std::uint32_t>(e * kAzimuthBins + a);
}

// For each type with demonstrated lines, the sectors covered from each direction bin: sector q
// turns the object by its centre angle about the vertical; it is covered when under one of the
// demonstrated orientations a line lies within facing_cover_deg of the direction (under every
// one: story_1 took a median of 154 views instead of 90, bench_session_matrix).
void CoverageSearch::prepare_facing_masks() {
  const int ns = params_.facing_sectors;
  const double sector = 2.0 * geometry::kPi / ns;
  const double min_cos = std::cos(geometry::deg_to_rad(params_.facing_cover_deg));
  facing_masks_.assign(types_.size(), {});
  for (std::size_t b = 0; b < types_.size(); ++b) {
    const auto it = params_.facing_lines_by_type.find(types_[b]);
    if (it == params_.facing_lines_by_type.end() || it->second.empty()) continue;
    auto& masks = facing_masks_[b];
    masks.assign(static_cast<std::size_t>(kElevationBins) * kAzimuthBins, 0);
    for (int q = 0; q < ns; ++q) {
      // Turning the object by ψ is turning the direction by −ψ against its lines.
      const Eigen::Matrix3d unturn =
          Eigen::AngleAxisd(-(q + 0.5) * sector, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      for (int e = 0; e < kElevationBins; ++e) {
        for (int a = 0; a < kAzimuthBins; ++a) {
          const Eigen::Vector3d d = unturn * bin_centre(e, a);
          bool seen = false;
          for (const auto& lines : it->second) {
            for (const auto& l : lines) seen = seen || l.dot(d) >= min_cos * l.norm();
          }
          if (seen) masks[static_cast<std::size_t>(e) * kAzimuthBins + a] |= std::uint32_t{1} << q;
        }
      }
    }
  }
}

void CoverageSearch::prepare_heights(double z_min, double z_max) {
  double lo = z_min - params_.height_margin_m, hi = z_max + params_.height_margin_m;
  if (!(lo <= hi)) {
    lo = 0.5;
    hi = 1.5;
  }
  const double hstep = std::max(params_.height_step_m, 1e-3);
  for (double z = lo; z <= hi + 1e-9; z += hstep) heights_.push_back(z);
}

// Robot positions: the scenario's (where standable), else the standable cells in raster order
// on a fine lattice, each kept unless a kept position lies within the spacing: every standable
// region gets positions, narrow corridors included.
void CoverageSearch::place_positions_on_map(const scene::CostGrid& grid) {
  auto standable = [&](double x, double y) {
    return grid.standable(x, y, nbv_.occupancy_threshold);
  };
  if (!params_.positions.empty()) {
    for (const auto& p : params_.positions) {
      if (standable(p.x(), p.y())) positions_.push_back(p);
    }
    return;
  }
  const double sp = std::max(params_.grid_spacing_m, 1e-3);
  const double step = std::min(0.05, sp / 4);
  const double bx = grid.min_x(), by = grid.min_y();
  std::map<std::pair<int, int>, std::vector<Eigen::Vector2d>> near;
  for (double y = by + step / 2; y < grid.max_y(); y += step) {
    stop_if_requested(stop_);
    for (double x = bx + step / 2; x < grid.max_x(); x += step) {
      if (!standable(x, y)) continue;
      const int i = static_cast<int>((x - bx) / sp), j = static_cast<int>((y - by) / sp);
      bool close = false;
      for (int dj = -1; dj <= 1 && !close; ++dj) {
        for (int di = -1; di <= 1 && !close; ++di) {
          const auto it = near.find({i + di, j + dj});
          if (it == near.end()) continue;
          for (const auto& q : it->second) close = close || (q - Eigen::Vector2d(x, y)).norm() < sp;
        }
      }
      if (close) continue;
      positions_.emplace_back(x, y);
      near[{i, j}].emplace_back(x, y);
    }
  }
}

// Target columns: lattice cells within target_depth_m of the free space (or, with every_cell,
// of the standable space) that are not themselves free.
void CoverageSearch::place_targets_on_map(const scene::CostGrid& grid) {
  const int thr = nbv_.occupancy_threshold;
  const double s = std::max(params_.target_spacing_m, 1e-3);
  const double x0 = grid.min_x(), y0 = grid.min_y();
  const int W = std::max(1, static_cast<int>(std::ceil((grid.max_x() - x0) / s)));
  const int H = std::max(1, static_cast<int>(std::ceil((grid.max_y() - y0) / s)));
  std::vector<Cell> cls(static_cast<std::size_t>(W) * H, Cell::Other);
  // A lattice cell is blocked if any occupied map cell lies in it (thin walls included).
  const auto& occ = grid.occupancy();
  for (int r = 0; r < occ.height; ++r) {
    stop_if_requested(stop_);
    for (int c = 0; c < occ.width; ++c) {
      if (occ.cells[static_cast<std::size_t>(r) * occ.width + c] <= thr) continue;
      const double x = occ.origin_x_m + (c + 0.5) * occ.resolution_m;
      const double y = occ.origin_y_m + (r + 0.5) * occ.resolution_m;
      const int i = std::clamp(static_cast<int>((x - x0) / s), 0, W - 1);
      const int j = std::clamp(static_cast<int>((y - y0) / s), 0, H - 1);
      cls[static_cast<std::size_t>(j) * W + i] = Cell::Blocked;
    }
  }
  for (int j = 0; j < H; ++j) {
    stop_if_requested(stop_);
    for (int i = 0; i < W; ++i) {
      auto& k = cls[static_cast<std::size_t>(j) * W + i];
      if (k == Cell::Blocked) continue;
      const double x = x0 + (i + 0.5) * s, y = y0 + (j + 0.5) * s;
      const int v = params_.every_cell ? grid.value_at(x, y) : grid.occupancy_at(x, y);
      if (v >= 0 && v <= thr) k = Cell::Source;
    }
  }
  const std::vector<double> dist = distances_from_sources(cls, W, H, s);
  for (std::size_t k = 0; k < cls.size(); ++k) {
    if (cls[k] != Cell::Source && std::isfinite(dist[k])) {
      columns_.emplace_back(x0 + (static_cast<double>(k % W) + 0.5) * s,
                            y0 + (static_cast<double>(k / W) + 0.5) * s);
    }
  }
}

// Distances from the source cells through cells that are not blocked (8-connected, Dijkstra),
// up to target_depth_m; infinity beyond.
std::vector<double> CoverageSearch::distances_from_sources(const std::vector<Cell>& cls, int W,
                                                           int H, double s) const {
  std::vector<double> dist(cls.size(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (std::size_t k = 0; k < cls.size(); ++k) {
    if (cls[k] == Cell::Source) {
      dist[k] = 0.0;
      queue.emplace(0.0, k);
    }
  }
  for (std::size_t popped = 0; !queue.empty(); ++popped) {
    if ((popped & 0xFFFF) == 0) stop_if_requested(stop_);
    const auto [d, k] = queue.top();
    queue.pop();
    if (d > dist[k] || cls[k] == Cell::Blocked) continue;
    const int i = static_cast<int>(k % W), j = static_cast<int>(k / W);
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        if ((di == 0 && dj == 0) || i + di < 0 || i + di >= W || j + dj < 0 || j + dj >= H)
          continue;
        const std::size_t n = static_cast<std::size_t>(j + dj) * W + (i + di);
        const double nd = d + s * ((di != 0 && dj != 0) ? std::sqrt(2.0) : 1.0);
        if (nd <= params_.target_depth_m + 1e-9 && nd < dist[n]) {
          dist[n] = nd;
          queue.emplace(nd, n);
        }
      }
    }
  }
  return dist;
}

// Without a map: positions in a square around the start, targets in it and within reach.
void CoverageSearch::place_around_start(const robot::RobotConfiguration& start) {
  const double sp = std::max(params_.grid_spacing_m, 1e-3);
  const double half = params_.no_map_half_size_m;
  if (!params_.positions.empty()) {
    positions_ = params_.positions;
  } else {
    for (double dx = -half; dx <= half + 1e-9; dx += sp) {
      for (double dy = -half; dy <= half + 1e-9; dy += sp)
        positions_.emplace_back(start.x + dx, start.y + dy);
    }
  }
  const double s = std::max(params_.target_spacing_m, 1e-3);
  const double reach = half + nbv_.frustum.fcp_m;
  for (double dx = -reach; dx <= reach + 1e-9; dx += s) {
    stop_if_requested(stop_);
    for (double dy = -reach; dy <= reach + 1e-9; dy += s)
      columns_.emplace_back(start.x + dx, start.y + dy);
  }
}

// Target columns bucketed on a coarse grid for frustum queries.
void CoverageSearch::bucket_targets() {
  if (columns_.empty()) return;
  Eigen::Vector2d lo2 = columns_.front(), hi2 = columns_.front();
  for (const auto& c : columns_) {
    lo2 = lo2.cwiseMin(c);
    hi2 = hi2.cwiseMax(c);
  }
  bucket_origin_ = lo2;
  bucket_w_ = static_cast<int>((hi2.x() - lo2.x()) / bucket_m_) + 1;
  bucket_h_ = static_cast<int>((hi2.y() - lo2.y()) / bucket_m_) + 1;
  buckets_.assign(static_cast<std::size_t>(bucket_w_) * bucket_h_, {});
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    const int i = static_cast<int>((columns_[k].x() - lo2.x()) / bucket_m_);
    const int j = static_cast<int>((columns_[k].y() - lo2.y()) / bucket_m_);
    buckets_[static_cast<std::size_t>(j) * bucket_w_ + i].push_back(static_cast<std::uint32_t>(k));
  }
}

// Candidate views: every position × azimuth × elevation that is reachable and sees a target.
void CoverageSearch::collect_candidates() {
  const int n_az = std::max(1, static_cast<int>(std::lround(360.0 / params_.azimuth_step_deg)));
  const double h = nbv_.robot.head_height_m;
  for (const auto& p : positions_) {
    stop_if_requested(stop_);
    for (int a = 0; a < n_az; ++a) {
      const double az = geometry::deg_to_rad(params_.azimuth_step_deg * a);
      for (double el_deg : params_.elevations_deg) {
        const double el = geometry::deg_to_rad(el_deg);
        const Pose view(Eigen::Vector3d(p.x(), p.y(), h),
                        Eigen::Quaterniond(Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) *
                                           Eigen::AngleAxisd(-el, Eigen::Vector3d::UnitY())));
        if (!robot::inverse_kinematics(nbv_.robot, view, {p.x(), p.y(), az, 0.0, 0.0})) continue;
        auto covered = targets_in(view);
        if (covered.empty()) continue;
        views_.push_back({view, std::move(covered), false});
      }
    }
  }
}

// Calls f(column) for each target column in the buckets within `reach` of `c` (a superset of
// the columns within reach).
template <class F>
void CoverageSearch::for_columns_near(const Eigen::Vector2d& c, double reach, F&& f) const {
  const int i0 = std::max(0, static_cast<int>((c.x() - reach - bucket_origin_.x()) / bucket_m_));
  const int i1 =
      std::min(bucket_w_ - 1, static_cast<int>((c.x() + reach - bucket_origin_.x()) / bucket_m_));
  const int j0 = std::max(0, static_cast<int>((c.y() - reach - bucket_origin_.y()) / bucket_m_));
  const int j1 =
      std::min(bucket_h_ - 1, static_cast<int>((c.y() + reach - bucket_origin_.y()) / bucket_m_));
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      for (std::uint32_t col : buckets_[static_cast<std::size_t>(j) * bucket_w_ + i]) f(col);
    }
  }
}

std::vector<CoverageSearch::Look> CoverageSearch::targets_in(const Pose& view) const {
  std::vector<Look> out;
  if (columns_.empty()) return out;
  const Pose left = robot::left_camera_pose(nbv_.robot, view);
  const Pose right = robot::right_camera_pose(nbv_.robot, view);
  const Eigen::Matrix3d lt = left.orientation.toRotationMatrix().transpose();
  const Eigen::Matrix3d rt = right.orientation.toRotationMatrix().transpose();
  const double reach = nbv_.frustum.fcp_m + nbv_.robot.stereo_baseline_m;
  const Eigen::Vector2d c = view.position.head<2>();
  // The distance from a point (camera frame) to the frustum's border; negative outside.
  const geometry::FrustumPlanes planes(nbv_.frustum);
  auto room = [&planes](const Eigen::Vector3d& x) { return planes.room(x); };
  const std::size_t nh = heights_.size();
  const int ns = params_.facing_sectors;
  const double sector = 2.0 * geometry::kPi / ns;
  const double cover = geometry::deg_to_rad(params_.facing_cover_deg);
  for_columns_near(c, reach, [&](std::uint32_t col) {
    if ((columns_[col] - c).norm() > reach) return;
    // The facing sectors a look from the camera's side covers.
    const Eigen::Vector2d to_camera = c - columns_[col];
    const double phi = std::atan2(to_camera.y(), to_camera.x());
    std::uint32_t sectors = 0;
    for (int q = 0; q < ns; ++q) {
      if (geometry::planar_angle_distance(phi, (q + 0.5) * sector) <= cover + 1e-12)
        sectors |= std::uint32_t{1} << q;
    }
    if (sectors == 0) return;
    for (std::size_t k = 0; k < nh; ++k) {
      const Eigen::Vector3d p(columns_[col].x(), columns_[col].y(), heights_[k]);
      const double l = room(lt * (p - left.position));
      const double r = room(rt * (p - right.position));
      double both = std::min(l, r);
      if (nbv_.frustum_mode == geometry::FrustumMode::Union) both = std::max(l, r);
      if (nbv_.frustum_mode == geometry::FrustumMode::Left) both = l;
      if (nbv_.frustum_mode == geometry::FrustumMode::Right) both = r;
      if (both >= min_margin_) {
        out.push_back({static_cast<std::uint32_t>(col * nh + k), sectors,
                       direction_bin(view.position - p), static_cast<float>(both)});
      }
    }
  });
  std::sort(out.begin(), out.end(),
            [](const Look& a, const Look& b) { return a.target < b.target; });
  return out;
}

std::vector<std::size_t> CoverageSearch::type_indices(const std::vector<std::string>& types) const {
  std::vector<std::size_t> out;
  for (const auto& t : types) {
    const auto it = std::lower_bound(types_.begin(), types_.end(), t);
    if (it != types_.end() && *it == t)
      out.push_back(static_cast<std::size_t>(it - types_.begin()));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void CoverageSearch::record(const Pose& view, const std::vector<std::string>& types) {
  const auto idx = type_indices(types);
  if (idx.empty()) return;
  const std::size_t nt = types_.size();
  for (const Look& l : targets_in(view)) {
    for (std::size_t b : idx) {
      const std::size_t i = l.target * nt + b;
      const Cover c = cover_of(b, l);
      const std::uint32_t now = c.sure | (c.glimpse & glimpsed_[i]);
      glimpsed_[i] |= c.glimpse;
      if ((now & ~searched_[i]) != 0) reopened_[i] = 0;
      searched_[i] |= now;
    }
  }
}

CoverageSearch::Cover CoverageSearch::cover_of(std::size_t b, const Look& l) const {
  if (l.room < margins_[b]) return {};
  const std::uint32_t covers = sectors_for(b, l);
  if (facing_masks_[b].empty() || l.room >= margins_[b] + slack_) return {covers, 0};
  return {0, covers};
}

void CoverageSearch::reopen(const std::string& type, const Eigen::Vector3d& position,
                            double radius) {
  const auto idx = type_indices({type});
  if (idx.empty() || columns_.empty()) return;
  const std::size_t nt = types_.size(), nh = heights_.size();
  const Eigen::Vector2d c = position.head<2>();
  std::vector<std::uint32_t> opened;
  for_columns_near(c, radius, [&](std::uint32_t col) {
    for (std::size_t k = 0; k < nh; ++k) {
      const Eigen::Vector3d p(columns_[col].x(), columns_[col].y(), heights_[k]);
      if ((p - position).norm() > radius) continue;
      const auto t = static_cast<std::uint32_t>(col * nh + k);
      searched_[t * nt + idx[0]] = 0;
      glimpsed_[t * nt + idx[0]] = 0;
      reopened_[t * nt + idx[0]] = 1;
      opened.push_back(t);
    }
  });
  // The views taken before may look at the place again.
  std::sort(opened.begin(), opened.end());
  for (auto& v : views_) {
    if (!v.taken) continue;
    for (const Look& l : v.covered) {
      if (std::binary_search(opened.begin(), opened.end(), l.target)) {
        v.taken = false;
        break;
      }
    }
  }
}

double CoverageSearch::move_seconds(const robot::RobotConfiguration& from,
                                    const robot::RobotConfiguration& to) const {
  const double d = std::hypot(to.x - from.x, to.y - from.y);
  const double base = d / params_.base_speed_m_s +
                      robot::base_rotation_angle(from, to) / params_.base_rot_speed_rad_s;
  const double ptu = std::max(std::abs(to.pan - from.pan), std::abs(to.tilt - from.tilt)) /
                     params_.ptu_speed_rad_s;
  return std::max(base, ptu);
}

std::optional<CoverageView> CoverageSearch::next(const std::vector<std::string>& missing,
                                                 const robot::RobotConfiguration& current) {
  const auto idx = type_indices(missing);
  if (idx.empty()) return std::nullopt;
  const std::size_t nt = types_.size();
  std::vector<char> open(idx.size()), best_open(idx.size());
  std::size_t best = views_.size();
  double best_score = -1.0;
  double best_gain = 0;
  for (std::size_t i = 0; i < views_.size(); ++i) {
    auto& v = views_[i];
    if (v.done()) continue;
    double gain = 0;
    std::fill(open.begin(), open.end(), 0);
    for (const Look& l : v.covered) {
      for (std::size_t k = 0; k < idx.size(); ++k) {
        const std::size_t i = l.target * nt + idx[k];
        const Cover c = cover_of(idx[k], l);
        const std::uint32_t before = searched_[i];
        // A sure sector counts 2, a glimpsed one (half of what two near looks cover) 1.
        const int n = 2 * std::popcount(c.sure & ~before) + std::popcount(c.glimpse & ~before);
        if (n == 0) continue;
        // Most objects are detectable from most sides: a first look weighs more than the
        // further sectors it covers; a place where an object was given up more again.
        const bool first = before == 0 && glimpsed_[i] == 0;
        const std::int64_t g = n + (first ? (c.sure != 0 ? 2 : 1) * first_look_ : 0);
        const double w = reopened_[i] ? std::max(reopen_weight_, weight_[i]) : weight_[i];
        gain += w * static_cast<double>(g);
        open[k] = true;
      }
    }
    if (gain == 0) continue;
    const auto config = robot::inverse_kinematics(nbv_.robot, v.view, current);
    if (!config) {
      v.unreachable = true;
      continue;
    }
    double detect = params_.detection_setup_s;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      if (!open[k]) continue;
      const auto it = nbv_.detection_seconds.find(types_[idx[k]]);
      detect += it != nbv_.detection_seconds.end() ? it->second : params_.default_detection_s;
    }
    const double score =
        static_cast<double>(gain) / (params_.move_weight * move_seconds(current, *config) + detect);
    if (score > best_score) {
      best_score = score;
      best = i;
      best_gain = gain;
      best_open = open;
    }
  }
  if (best == views_.size()) return std::nullopt;
  views_[best].taken = true;
  CoverageView out;
  out.view = views_[best].view;
  out.gain = std::llround(best_gain);
  for (std::size_t k = 0; k < idx.size(); ++k) {
    if (best_open[k]) out.types.push_back(types_[idx[k]]);
  }
  return out;
}

std::size_t CoverageSearch::views_left() const {
  return static_cast<std::size_t>(
      std::count_if(views_.begin(), views_.end(), [](const Candidate& c) { return !c.done(); }));
}

}  // namespace asr::search
