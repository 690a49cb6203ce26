#pragma once
// Uninformed direct search (ALGORITHMS.md §9.2; docs/ALGORITHMS.md "Uninformed search as
// built"): the candidate views are robot positions on a grid over the standable space × PTU
// poses (azimuths × elevations). They cover *target points*: the places an object can lie,
// i.e. the cells the map does not mark free (furniture, shelves) next to the free space, at
// the heights the demonstrations show. An object there may face any horizontal direction, so
// a target is searched once looks from around it cover every facing sector. Views are taken
// greedily by the (target, missing type, sector) triples they newly cover per second of robot
// time; every viewport the
// session visits, informed or not, counts as searched for its types. The search is exhausted
// when no view covers an unsearched pair.
#include <cstdint>
#include <map>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "engine/geometry/pose.hpp"
#include "engine/nbv/planner.hpp"
#include "engine/robot/robot_model.hpp"

namespace asr::search {

struct CoverageParameters {
  // direct.grid_spacing_m: robot positions. 0.35 m, chosen by bench_session_matrix: with 0.75 m
  // the cupboard world's plate, seen only from deep in a 15 cm corridor, was missed in 2 of 10
  // runs (docs/PERFORMANCE.md).
  double grid_spacing_m = 0.35;
  double azimuth_step_deg = 30.0;                                  // direct.azimuth_step_deg
  std::vector<double> elevations_deg = {-40.0, -20.0, 0.0, 20.0};  // direct.elevations_deg
  std::vector<Eigen::Vector2d> positions;  // robot positions given by the scenario; empty: grid
  double target_spacing_m = 0.1;           // lattice of target points
  double target_depth_m = 0.6;             // how far targets reach into the space not mapped free
  // false: targets are the cells the map does not mark free (furniture, unknown) within
  // target_depth_m of free space; true: every cell the robot cannot stand on within
  // target_depth_m of where it can (for maps that show furniture as free space).
  bool every_cell = false;
  // A target counts as seen for a type when the frustum leaves this much room around it: the
  // type's margin (the middle half extent of its box, so that a flat plate fits lying down),
  // else the default.
  double object_margin_m = 0.05;
  std::map<std::string, double> margin_by_type;
  // An object faces an unknown horizontal direction: a look from azimuth φ (target → camera)
  // covers the facing sectors whose centre lies within facing_cover_deg of φ. A target is
  // searched for a type once all its sectors are covered (or no view can cover the rest).
  int facing_sectors = 8;
  double facing_cover_deg = 60.0;
  // How a type lies, where the demonstrations show it: its lines of sight (world frame) under
  // each demonstrated orientation. With them a look covers a facing sector (the object turned
  // about the vertical by the sector's angle) when, under one of the orientations, one of the
  // lines lies within facing_cover_deg of the direction to the camera — so a plate lying flat is
  // seen from every side at once, and a look from below sees nothing of it. A type without them
  // faces one horizontal direction (the planar rule above).
  std::map<std::string, std::vector<std::vector<Eigen::Vector3d>>> facing_lines_by_type;
  // Whether a session fills facing_lines_by_type from its demonstrations. On by default since
  // the sixteenth session, by bench_session_matrix with the places near a type's demonstrations
  // weighed first: the uninformed search alone (mode direct) then finds everything in every run
  // of story_1 and both breakfast worlds instead of none / half, and the combined search
  // succeeds as often under every sensing (3 failures of 200 either way) at about the same views
  // (story_1 52 instead of 48). Before that weighting it cost success under realistic sensing
  // (11 of 160 runs failed instead of 6) and the search alone in the breakfast worlds. With the
  // missing objects' own places (seventeenth session) the planar rule needs fewer views in
  // story_1 (26 instead of 34) but fails more under realistic sensing (3 of 200 instead of 2;
  // the seed's world model 11 instead of 7): it stays on.
  bool facing_by_lines = true;
  // With lines of sight one look may cover every sector of a target at once, but the object lies
  // anywhere between the lattice's targets: a look whose frustum leaves less than the margin
  // plus line_look_slack_m around the target covers a sector only on its second such look (a
  // near miss is made up for, as the planar rule's looks from several sides do). Negative: half
  // the diagonal of a lattice cell (target_spacing_m across, height_step_m high).
  double line_look_slack_m = -1.0;
  double first_look_weight = 1.0;  // a target's first look also gains this × facing_sectors
  // The targets reopen() makes unsearched again count this many times what they cover (a place
  // where a found object was given up is worth more than a place never looked at).
  double reopen_weight = 10.0;
  // Where each type was demonstrated (world frame; the session fills it from its models'
  // demonstrations): targets within demonstrated_radius_m of one of its places count
  // demonstrated_weight times what they cover for it. The informed search has looked at the
  // places themselves; an object moved from there most likely lies near them, on the same
  // furniture. 1: every place alike. 3 within 1 m, by bench_session_matrix: story_1 (its second
  // plate 0.9 m from its recorded place) 52 views instead of 74 (planar facing: 48 instead of
  // 111), the other worlds the same or better; within 0.5 m, which leaves the plate outside, 82
  // (planar: 155) (docs/PERFORMANCE.md).
  std::map<std::string, std::vector<Eigen::Vector3d>> demonstrated_by_type;
  // Whether the session fills it, for a type, with the places of its objects still missing when
  // the uninformed search starts (true; a type none of whose missing objects was demonstrated
  // takes the places of all of its objects) or with the places of every object of the type.
  // The missing plate of story_1 shares its type with a plate on the table: weighing the table's
  // places too, the search looked there first (median 52 views instead of 34,
  // bench_session_matrix).
  bool demonstrated_missing_objects = true;
  double demonstrated_weight = 3.0;
  double demonstrated_radius_m = 1.0;
  double height_step_m = 0.15;      // target heights: the demonstrated z range …
  double height_margin_m = 0.15;    // … widened by this margin
  double no_map_half_size_m = 2.0;  // without a map: positions in this square around the start
  // Planning estimates of robot time (the MILD's defaults, ALGORITHMS.md §11.1).
  double base_speed_m_s = 0.35;
  double base_rot_speed_rad_s = 1.0;
  double ptu_speed_rad_s = 1.0;
  double detection_setup_s = 2.0;
  double default_detection_s = 3.0;
  double move_weight = 1.0;  // weight of the move time against the detection time in the order
};

struct CoverageView {
  geometry::Pose view;
  std::vector<std::string> types;  // the missing types it can still find, by name
  // (target, type, facing sector) triples it newly covers, weighted: 2 for a sure look, 1 for a
  // near one (line_look_slack_m), more for first looks and reopened places.
  std::int64_t gain = 0;
};

class CoverageSearch {
 public:
  // `types`: every type the run may search; `z_min`/`z_max`: the demonstrated height range.
  // The candidates are prepared here (the map's size bounds the work); throws Cancelled once
  // `stop` is requested.
  CoverageSearch(CoverageParameters params, nbv::NbvParameters nbv, const scene::CostGrid* grid,
                 const robot::RobotConfiguration& start, std::vector<std::string> types,
                 double z_min, double z_max, std::stop_token stop = {});

  // Counts a visited viewport: the targets in its frustum are searched for `types`.
  void record(const geometry::Pose& view, const std::vector<std::string>& types);
  // Makes the targets within `radius` of `position` unsearched for `type` again (a found object
  // given up there: the place is worth another look).
  void reopen(const std::string& type, const Eigen::Vector3d& position, double radius);
  // The best unused view for the `missing` types from `current`; nullopt when no view covers a
  // target not yet searched for one of them.
  std::optional<CoverageView> next(const std::vector<std::string>& missing,
                                   const robot::RobotConfiguration& current);

  std::size_t target_count() const { return columns_.size() * heights_.size(); }
  std::size_t view_count() const { return views_.size(); }
  std::size_t views_left() const;
  const std::vector<Eigen::Vector2d>& positions() const { return positions_; }

 private:
  struct Look {
    std::uint32_t target;
    std::uint32_t sectors;    // facing sectors this look covers by the planar rule
    std::uint32_t direction;  // bin of the direction to the camera (facing_masks_)
    float room;               // distance from the target to the frustum's border
  };
  struct Candidate {
    geometry::Pose view;
    std::vector<Look> covered;
    bool taken = false;
    bool unreachable = false;
    bool done() const { return taken || unreachable; }
  };
  enum class Cell : char { Other, Source, Blocked };
  // The stages of the constructor.
  void prepare_types();
  void prepare_facing_masks();
  void prepare_heights(double z_min, double z_max);
  void place_positions_on_map(const scene::CostGrid& grid);
  void place_targets_on_map(const scene::CostGrid& grid);
  std::vector<double> distances_from_sources(const std::vector<Cell>& cls, int W, int H,
                                             double s) const;
  void place_around_start(const robot::RobotConfiguration& start);
  void bucket_targets();
  void weigh_demonstrated_places();
  void collect_candidates();

  std::vector<Look> targets_in(const geometry::Pose& view) const;
  template <class F>
  void for_columns_near(const Eigen::Vector2d& c, double reach, F&& f) const;
  static std::uint32_t direction_bin(const Eigen::Vector3d& to_camera);
  // The facing sectors of type `b` that look `l` covers.
  std::uint32_t sectors_for(std::size_t b, const Look& l) const {
    return facing_masks_[b].empty() ? l.sectors : facing_masks_[b][l.direction];
  }
  // What look `l` adds for type `b` at target×type index `i`: sectors it covers for sure and
  // sectors it glimpses (a near look of a line-masked type, counted on the second).
  struct Cover {
    std::uint32_t sure = 0, glimpse = 0;
  };
  Cover cover_of(std::size_t b, const Look& l) const;
  std::vector<std::size_t> type_indices(const std::vector<std::string>& types) const;
  double move_seconds(const robot::RobotConfiguration& from,
                      const robot::RobotConfiguration& to) const;

  CoverageParameters params_;
  nbv::NbvParameters nbv_;
  std::vector<std::string> types_;  // sorted
  std::vector<double> margins_;     // per type
  // Per type: the sectors a look covers by the bin of its direction to the camera; empty: the
  // planar rule.
  std::vector<std::vector<std::uint32_t>> facing_masks_;
  float min_margin_ = 0.0f;
  int first_look_ = 0;
  std::vector<Eigen::Vector2d> positions_;
  std::vector<Eigen::Vector2d> columns_;  // target xy
  std::vector<double> heights_;
  // Columns bucketed on a coarse grid for frustum queries.
  double bucket_m_ = 0.5;
  Eigen::Vector2d bucket_origin_ = Eigen::Vector2d::Zero();
  int bucket_w_ = 0, bucket_h_ = 0;
  std::vector<std::vector<std::uint32_t>> buckets_;
  std::vector<std::uint32_t> searched_;  // covered facing sectors per target × type
  std::vector<std::uint32_t> glimpsed_;  // sectors one near look covered (line masks), per same
  float slack_ = 0.0f;                   // line_look_slack_m resolved
  std::vector<char> reopened_;           // per target × type: reopened, not covered since
  double reopen_weight_ = 1.0;
  std::vector<double> weight_;  // per target × type: what a covered sector counts
  std::vector<Candidate> views_;
  std::stop_token stop_;
};

}  // namespace asr::search
