#pragma once
// The online world model of an ASR run (ALGORITHMS.md §8): found objects as merged detection
// hypotheses, the expected objects of the run's categories and what is still missing, and the
// viewports visited with the types searched there.
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "engine/geometry/pose.hpp"
#include "engine/ism/ism_model.hpp"
#include "engine/robot/robot_model.hpp"
#include "engine/scene/observation.hpp"

namespace asr::search {

inline constexpr int kConfirmationsForErringDetectors = 2;
// The hypotheses one key may hold at once (detections that agree with none of them add one).
inline constexpr std::size_t kMaxHypothesesPerKey = 16;

struct WorldModelParameters {
  double instance_separation_m = 0.1;  // wm.instance_separation_m
  int min_count = 1;                   // wm.min_count
  double viewport_filter_m = 0.225;    // wm.viewport_filter_m
  double viewport_filter_rad = geometry::deg_to_rad(15.0);
  // Ours: the detections a found object needs before a success may rest on it (1: the seed's,
  // one is enough). With more, a session searches an unconfirmed object again wherever a view
  // sees it and, before it ends in success, looks at the unconfirmed ones (from where each was
  // first seen when no view is planned); a found object that a view searched for and should have
  // seen but did not detect counts a miss: missed as often as detected, it is dropped (a false
  // positive or a wrong pose), and its key is missing again. A success never rests on an
  // unconfirmed object. 0: chosen by the robot (apply_capabilities: 1 with an exact detector,
  // kConfirmationsForErringDetectors otherwise), by bench_session_matrix.
  int confirmations = 0;
  // Ours: a detection whose z axis lies farther than this from a hypothesis' is not merged into
  // it (a wrong pose is weighed as a hypothesis of its own, not averaged in). The z axis, so that
  // objects symmetric about it (cups, plates) may come back with any yaw.
  double orientation_gate_rad = geometry::deg_to_rad(30.0);
};

struct Hypothesis {
  geometry::Pose pose;  // running mean
  int count = 0;
  int misses = 0;        // views that searched for it, should have seen it and did not
  bool touched = false;  // detected in the view being recorded
  // Where the robot was sent when it first detected it (the goal of its move; where it stood
  // when it did not move since).
  robot::RobotConfiguration seen_from;
  bool looked_again = false;  // the robot went back there to confirm it
  // Not confirmed where the robot could look again: not found (its key is searched again), but
  // its detections stay, so that one more detection here confirms it.
  bool suspended = false;
};

// A found object not yet detected `confirmations` times.
struct Unconfirmed {
  ism::MemberKey key;
  geometry::Pose pose;
  robot::RobotConfiguration seen_from;
  bool looked_again = false;
};

// Where a found object was given up (dropped as missed as often as detected, or set aside):
// the place is worth searching again for its type, whatever the viewports before said.
struct ReleasedPlace {
  std::string type;
  Eigen::Vector3d position;
  std::size_t after_viewports = 0;  // it counts after this many recorded viewports
};

struct Viewport {
  geometry::Pose view;
  std::vector<std::string> searched_types;
  robot::RobotConfiguration configuration;
  double robot_seconds = 0.0;  // robot time when it was recorded
  std::vector<std::string> found_types;
};

class WorldModel {
 public:
  explicit WorldModel(WorldModelParameters params = {}) : params_(params) {}

  // expected(key) = the largest number of occurrences of the key in one demonstration snapshot.
  void expect_from(const scene::Demonstration& demo);
  const std::map<ism::MemberKey, int>& expected() const { return expected_; }

  // Adds a detection; returns true if it made a key found that was not found before (or a
  // new instance of it).
  bool add_detection(const scene::ObjectObservation& detection);

  // Around the detections of one view: begin, add_detection for each, then end with the types
  // searched and whether the view should have seen an object of a type at a pose. Ending counts
  // the misses (with confirmations > 1) and drops the hypotheses missed as often as detected;
  // returns whether a hypothesis was dropped or became confirmed.
  void begin_view(const robot::RobotConfiguration& from = {});
  bool end_view(const std::vector<std::string>& searched,
                const std::function<bool(const std::string& type, const geometry::Pose&)>& seen);
  // The unconfirmed hypotheses a success would rest on: those of keys that the confirmed ones
  // do not already fill as often as expected.
  std::vector<Unconfirmed> unconfirmed() const;
  // Drops the unconfirmed hypotheses of keys that the confirmed ones already fill (a second
  // "cup" where a confirmed cup stands is a false positive or a wrong pose).
  void drop_redundant();
  // Suspends every hypothesis unconfirmed() lists (see Hypothesis::suspended); returns how many.
  std::size_t suspend_unconfirmed();
  // Marks an unconfirmed hypothesis (as unconfirmed() gave it) as looked at again from where it
  // was first seen.
  void mark_looked_again(const Unconfirmed& u);

  // Found hypotheses (count ≥ min_count) as observations, by key then creation order.
  std::vector<scene::ObjectObservation> found_objects() const;
  int found_count(const ism::MemberKey& key) const;
  // Keys with found < expected, with the number still missing.
  std::map<ism::MemberKey, int> missing() const;
  bool all_found() const { return missing().empty(); }

  // Records a visited viewport; the places the view that it ends gave up are released after it.
  void record_viewport(Viewport v);
  const std::vector<Viewport>& viewports() const { return viewports_; }
  // Every place given up so far, in order.
  const std::vector<ReleasedPlace>& released() const { return released_; }
  // The types of `types` not yet searched from a recorded viewport within the filter distance
  // and angle of `view` (§6.11, §9.2).
  std::vector<std::string> not_yet_searched(const geometry::Pose& view,
                                            const std::vector<std::string>& types) const;

 private:
  bool counts_as_found(const Hypothesis& h) const;
  // The hypotheses unconfirmed() lists, as (key, index into its hypotheses).
  std::vector<std::pair<ism::MemberKey, std::size_t>> unconfirmed_indices() const;
  bool confirmed(const Hypothesis& h) const;
  int confirmed_count(const std::vector<Hypothesis>& hyps) const;

  WorldModelParameters params_;
  std::map<ism::MemberKey, int> expected_;
  std::map<ism::MemberKey, std::vector<Hypothesis>> hypotheses_;
  std::vector<Viewport> viewports_;
  std::vector<ReleasedPlace> released_;
  std::vector<ReleasedPlace> released_in_view_;  // by end_view, until its viewport is recorded
  bool confirmed_in_view_ = false;       // a hypothesis reached `confirmations` in this view
  robot::RobotConfiguration view_from_;  // where the view being recorded was taken
};

}  // namespace asr::search
