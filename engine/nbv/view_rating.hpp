#pragma once
// Rating candidate views (ALGORITHMS.md §6.3–6.4; seed Algorithm 24): the utility
// u = u_a·u_d·u_n of every prediction a view sees, summed per object type. Two paths give the
// same numbers: utility() rates one prediction for one view as the spec states it;
// ViewRater::rate_position rates every orientation at one camera position at once, sharing the
// per-prediction work (its direction, u_n) and skipping orientations whose axis cannot lie
// within the u_a cone of the prediction (a direction lookup table).
#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "engine/common/executor.hpp"
#include "engine/geometry/kernel.hpp"
#include "engine/geometry/pose.hpp"
#include "engine/nbv/orientation_table.hpp"
#include "engine/nbv/planner.hpp"

namespace asr::nbv {

// A view's frame and its two cameras (±B/2 along the view's y axis).
struct ViewGeometry {
  Eigen::Vector3d centre;
  Eigen::Matrix3d R;  // view → world
  Eigen::Vector3d axis;
  Eigen::Vector3d left, right;     // camera centres
  geometry::FrustumPlanes planes;  // of both cameras, built once for the view's many tests
};
ViewGeometry view_geometry(const geometry::Pose& view, const NbvParameters& p);

// The prediction (its whole box) inside the frusta the mode asks for, at least `margin_m` from
// every border.
bool in_view(const ViewGeometry& g, const NbvPrediction& pr, const NbvParameters& p,
             double margin_m = 0.0);

// u = u_a·u_d·u_n of one prediction for one view (§6.4); 0 outside the frustum.
double utility(const ViewGeometry& g, const NbvPrediction& pr, const NbvParameters& p);

// The predictions of one plan with their object types (sorted by name) and each one's type. The
// predictions are its own or, to spare a copy of a large cloud, the caller's (which must then
// outlive it).
class TypedPredictions {
 public:
  const std::vector<NbvPrediction>& predictions() const { return borrowed_ ? *borrowed_ : owned_; }
  std::vector<std::string> types;
  std::vector<std::size_t> type_of;  // per prediction, an index into types

 private:
  friend TypedPredictions with_types(std::vector<NbvPrediction> predictions);
  friend TypedPredictions with_types_of(const std::vector<NbvPrediction>& predictions);
  void index_types();
  std::vector<NbvPrediction> owned_;
  const std::vector<NbvPrediction>* borrowed_ = nullptr;
};
TypedPredictions with_types(std::vector<NbvPrediction> predictions);
// The same over the caller's predictions, not copied.
TypedPredictions with_types_of(const std::vector<NbvPrediction>& predictions);

// A candidate view: camera position (at head height), orientation, utility per type.
struct Candidate {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  int orientation = -1;  // index into the rater's orientations; -1 = none of them
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  std::vector<double> utility;  // per type
  double total = 0.0;
};

// What rating one camera position gives (ViewRater::rate_position): each orientation with a
// utility > 0, in orientation order, with its total; their per-type utilities side by side
// (`types` each). A Candidate is made of one only when it is offered (ViewRater::candidate):
// most never are, and a Candidate per rated view was an allocation each.
struct PositionRating {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  std::size_t types = 0;
  std::vector<int> orientations;
  std::vector<double> totals;
  std::vector<double> utilities;
  std::size_t size() const { return orientations.size(); }
  bool empty() const { return orientations.empty(); }
};

// Points (the predictions' positions, the bound groups' centres) bucketed on xy cells of size
// `cell` for range queries.
class PointIndex {
 public:
  PointIndex() = default;
  PointIndex(std::vector<Eigen::Vector3d> points, double cell);
  // Calls f(i) for each point i within `radius` of c.
  template <class F>
  void within(const Eigen::Vector3d& c, double radius, F&& f) const;
  // Whether any point lies within `radius` of c (stops at the first).
  bool any_within(const Eigen::Vector3d& c, double radius) const;

 private:
  // Calls f(i) for each point i within `radius` of c until f returns true; whether it did.
  template <class F>
  bool visit(const Eigen::Vector3d& c, double radius, F&& f) const;
  static std::uint64_t pack(long long x, long long y) {
    return (static_cast<std::uint64_t>(x + (1ll << 31)) << 32) ^
           static_cast<std::uint64_t>(y + (1ll << 31));
  }
  long long cell_of(double v) const { return static_cast<long long>(std::floor(v / cell_)); }
  struct Slot;
  // The cell `key`, or nullptr if it holds no point.
  const Slot* find(std::uint64_t key) const;

  double cell_ = 1.0;
  // The points cell by cell, each cell's in index order, and their indices: a cell's points are
  // read side by side.
  std::vector<Eigen::Vector3d> points_;
  std::vector<int> ids_;
  // The non-empty cells by key: open addressing with linear probing, at most half full. Each
  // holds the range of its points in points_/ids_ and their bounding box (a query skips a cell
  // whose box lies beyond its radius: clustered clouds leave most of a cell empty).
  struct Slot {
    std::uint64_t key = 0;
    std::size_t begin = 0, end = 0;  // end == 0: empty
    Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  };
  std::vector<Slot> slots_;
  int shift_ = 64;
};

class ViewRater {
 public:
  // `cloud` must outlive the rater; `table` is built for p's cone. The rater fetches the widened
  // tables of its orientation bound (OrientationTable::shared_widened); `stop` cancels building
  // them. With an executor it builds its groups of predictions and fetches the tables side by
  // side.
  ViewRater(const TypedPredictions& cloud, std::shared_ptr<const OrientationTable> table,
            const NbvParameters& p, const std::stop_token& stop = {}, Executor* executor = nullptr);

  const std::vector<Eigen::Quaterniond>& orientations() const { return table_->orientations(); }
  // Whether a prediction lies within the far clipping plane of the camera at xy.
  bool near_predictions(const Eigen::Vector2d& xy) const;

  // Per-thread work space of rate_position.
  struct Scratch {
    std::vector<double> acc;  // orientation × type
    std::vector<char> touched;
    std::vector<double> bound;  // orientation_bound's, per orientation
    std::vector<double> fine;   // tighten_bound's sums
    std::vector<char> live;     // the orientations whose bound exceeds what is needed
  };
  // Every orientation at xy with a utility > 0, in orientation order (`out` is overwritten); with
  // `live` (one flag per orientation), only the orientations it flags.
  void rate_position(const Eigen::Vector2d& xy, PositionRating& out, Scratch& scratch,
                     const std::vector<char>* live = nullptr) const;
  // Candidate k of a position's rating.
  Candidate candidate(const PositionRating& rating, std::size_t k) const;
  // An upper bound of the total utility any orientation at xy can reach (the bounded search,
  // ALGORITHMS.md as built), from groups of predictions (a voxel of side kBoundVoxelM, with the
  // directions of its active lines on a cube map): per group its count times a bound of u_n
  // (each line's angle to the camera less the voxel's and the direction cell's angular radius)
  // times the best u_d the group's distance range allows along an axis within the u_a cone
  // (u_a ≤ 1, frustum tests dropped). Holds for every camera position within `radius` of xy.
  // With `near`, the groups whose bound there is not 0 (the only ones that may add to any
  // orientation's utility at those positions) go into it, for orientation_bound.
  double utility_bound(const Eigen::Vector2d& xy, double radius = 0.0,
                       std::vector<int>* near = nullptr) const;
  // An upper bound of the total utility of each orientation at xy (in scratch.bound), and their
  // maximum, so of the best one rate_position finds there (ALGORITHMS.md as built, "Bounds
  // inside a position"): per orientation, the sum over groups of predictions (voxels of side
  // kBoundVoxelM) of the group's count times bounds of u_a (the axis's angle to the group's
  // centre less the group's angular radius), u_d (the depth of the centre less the group's
  // radius) and u_n (as utility_bound's); frustum tests dropped.
  // With `near` (utility_bound's for a disc that holds xy), from those groups only.
  double orientation_bound(const Eigen::Vector2d& xy, Scratch& scratch,
                           const std::vector<int>* near = nullptr) const;
  // Tightens the bounds orientation_bound left in scratch for xy with smaller groups (voxels of
  // side kFineVoxelM), for the orientations whose bound exceeds `need` (the others keep theirs);
  // flags in scratch.live those whose bound still does. The new maximum.
  double tighten_bound(const Eigen::Vector2d& xy, Scratch& scratch, double need) const;
  // Flags in scratch.live the orientations whose bound in scratch exceeds `need`.
  void flag_live(Scratch& scratch, double need) const;
  // Whether orientation_bound is worth its cost: not when a widened table lists every
  // orientation in every cell (OrientationTable::kMaxListed), where it would visit them all for
  // every group.
  bool bounds_orientations() const { return bounds_orientations_; }
  // One view by the plain path: utility() of every prediction in reach, summed per type.
  Candidate rate_view(const Eigen::Vector2d& xy, const Eigen::Quaterniond& q) const;

 private:
  // Whether a box (centre x, half axes, in the view frame) is inside the frusta the mode asks for.
  bool stereo_sees(const Eigen::Vector3d& x, const Eigen::Matrix3d& box) const;
  // u_n of prediction i seen from `camera` along the unit direction dn (camera → prediction).
  double normal_utility(std::size_t i, const Eigen::Vector3d& dn) const;
  struct BoundGroup;
  std::vector<BoundGroup> voxel_groups(double side) const;
  double group_bound(const BoundGroup& g, const Eigen::Vector3d& camera, double radius) const;
  // A bound of u_n for every member of g seen from a camera in the unit direction `to_camera`
  // from g's centre, the members' directions within the angle of sine s (cosine cs) of it.
  double group_normal_bound(const BoundGroup& g, const Eigen::Vector3d& to_camera, double s,
                            double cs) const;
  // How a group looks from a camera, for the bounds of the orientations there: its offset,
  // distance and radius; whether the camera is within its sphere; else the direction, the sine
  // and cosine of its angular radius α and the cosine beyond which no axis gets anything; the
  // group's count times its bound of u_n.
  struct GroupSight {
    Eigen::Vector3d d, dn;
    double dist = 0, rho = 0, s = 0, cs = 1, cos_limit = 1, weight = 0;
    bool around = false;
  };
  // Whether any orientation at `camera` may get something from g (then `v` describes it).
  bool sight(const BoundGroup& g, const Eigen::Vector3d& camera, GroupSight& v) const;
  // The bound of orientation k's utility from the group `v` describes, −1 if it gets nothing.
  double sight_bound(const GroupSight& v, std::size_t k) const;
  // Adds g's bound of each orientation's utility at `camera` to `acc`, of the orientations
  // `live` flags (all without).
  void add_orientation_bounds(const BoundGroup& g, const Eigen::Vector3d& camera,
                              std::vector<double>& acc, const char* live) const;
  // Sums the bounds of `groups` (indexed by `index`, voxels of side `side`) at xy into acc.
  void sum_orientation_bounds(const std::vector<BoundGroup>& groups, const PointIndex& index,
                              double side, const Eigen::Vector2d& xy, std::vector<double>& acc,
                              const char* live, const std::vector<int>* near) const;
  // What prediction i adds to orientation k's utility at a camera (offset d, unit direction dn;
  // u_n computed once into `un`), −1 if k does not see it.
  double seen_utility(std::size_t k, std::size_t i, const Eigen::Vector3d& d,
                      const Eigen::Vector3d& dn, double& un) const;
  void add_prediction(const Eigen::Vector3d& camera, std::size_t i, Scratch& scratch,
                      const char* live) const;
  // f(i) for each point i of `index` within view_radius_ + `widen` of the point at the best depth
  // along orientation k's axis from `camera` (all that k can see, points or group centres within
  // `widen` of them), in the index's order.
  template <class F>
  void within_view(const PointIndex& index, const Eigen::Vector3d& camera, std::size_t k,
                   double widen, F&& f) const;
  // Adds orientation k's utility at `camera` from the predictions near its view.
  void add_orientation(const Eigen::Vector3d& camera, std::size_t k, Scratch& scratch) const;
  // Up to this many orientations of a position are rated (add_orientation) and fine-bounded
  // (sum_orientation_bounds) one by one, more in one pass over what is in reach: 2 measured best
  // of 1, 2, 4, 8 on bench_nbv's 15 × 400 rows (the lab's dense clusters lose from 4 on).
  static constexpr std::size_t kFewOrientations = 2;

  const TypedPredictions& cloud_;
  const NbvParameters& p_;
  std::shared_ptr<const OrientationTable> table_;
  double cone_, cos_cone_, reach_, view_radius_, best_depth_, depth_range_, half_baseline_,
      cos_normal_;
  double cos_cell_ = 1.0, sin_cell_ = 0.0;  // of the direction table's cell radius
  double sin_cone_ = 0.0;
  geometry::CosKernel ua_kernel_, un_kernel_;
  geometry::DistanceKernel ud_kernel_;
  geometry::FrustumPlanes planes_;
  PointIndex index_;  // of the predictions
  // The active lines of all predictions, reversed (object → camera becomes camera → object, so
  // that u_n's cosine is one dot product with the direction to the prediction), and where each
  // prediction's begin.
  std::vector<Eigen::Vector3d> reversed_lines_;
  std::vector<std::size_t> line_offsets_;
  std::vector<std::size_t> line_cells_;  // beside them: each line's (not reversed) cube-map cell
  // What add_prediction tests first about each prediction: a cone around its reversed active
  // lines (a direction to the prediction whose cosine with the axis is at most the limit is
  // beyond the normal angle of every line: u_n = 0; no active line: never within, 2), and
  // whether it has a box.
  struct Prefilter {
    Eigen::Vector3d line_axis = Eigen::Vector3d::UnitX();
    double line_cos_limit = 2.0;
    bool has_box = false;
  };
  std::vector<Prefilter> prefilters_;
  void build_prefilters();
  // Groups of predictions for utility_bound and the coarse orientation_bound, and an index of
  // their centres.
  struct BoundGroup {
    Eigen::Vector3d centre;  // of the members' bounding box
    double radius = 0.0;     // every member within it of the centre
    double count = 0.0;
    std::vector<Eigen::Vector3d> lines;  // cube-map cell centres of the members' active lines
    // A direction to the camera farther than `far` from line_axis has u_n = 0 (far = the normal
    // angle + the lines' angle from their mean + the cell radius); cos_far = -1 if far ≥ π.
    Eigen::Vector3d line_axis = Eigen::Vector3d::UnitX();
    double cos_far = -1.0, sin_far = 0.0;
  };
  std::vector<BoundGroup> groups_;
  PointIndex group_index_;
  // The smaller groups of tighten_bound, and the orientation tables both bounds read: an
  // orientation can see a member of a group whose directions spread by up to α only if its axis
  // lies within the cone + α of the group's direction, which the table widened by the first of
  // kWidenRad at least α lists (larger α: every orientation).
  std::vector<BoundGroup> fine_groups_;
  PointIndex fine_index_;
  static constexpr std::array<double, 3> kWidenRad = {0.05, 0.1, 0.2};
  std::array<std::shared_ptr<const OrientationTable>, kWidenRad.size()> widened_;
  std::array<double, kWidenRad.size()> sin_widen_{};
  bool bounds_orientations_ = true;
  // The orientations' view axes, side by side (the bounds read only the axis; through the
  // table's frames, 72 bytes apart, 15 x 400 took 3 % longer).
  std::vector<Eigen::Vector3d> axes_;
};

inline bool PointIndex::any_within(const Eigen::Vector3d& c, double radius) const {
  return visit(c, radius, [](int) { return true; });
}

template <class F>
void PointIndex::within(const Eigen::Vector3d& c, double radius, F&& f) const {
  visit(c, radius, [&](int i) {
    f(i);
    return false;
  });
}

inline const PointIndex::Slot* PointIndex::find(std::uint64_t key) const {
  if (slots_.empty()) return nullptr;
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = (key * 0x9E3779B97F4A7C15ull) >> shift_;; i = (i + 1) & mask) {
    const Slot& slot = slots_[i];
    if (slot.end == 0) return nullptr;
    if (slot.key == key) return &slot;
  }
}

template <class F>
bool PointIndex::visit(const Eigen::Vector3d& c, double radius, F&& f) const {
  const long long cx = cell_of(c.x()), cy = cell_of(c.y());
  const long long reach = static_cast<long long>(std::ceil(radius / cell_));
  const double r2 = radius * radius;
  // A cell whose box is farther than the radius holds no point within it (a margin of 1e-9
  // relative, far above the rounding of either distance).
  const double box_r2 = r2 * (1 + 1e-9) + 1e-12;
  for (long long dx = -reach; dx <= reach; ++dx) {
    for (long long dy = -reach; dy <= reach; ++dy) {
      const Slot* slot = find(pack(cx + dx, cy + dy));
      if (!slot) continue;
      const Eigen::Vector3d gap = (slot->lo - c).cwiseMax(c - slot->hi).cwiseMax(0.0);
      if (gap.squaredNorm() > box_r2) continue;
      for (std::size_t j = slot->begin; j < slot->end; ++j) {
        if ((points_[j] - c).squaredNorm() <= r2 && f(ids_[j])) return true;
      }
    }
  }
  return false;
}

}  // namespace asr::nbv
