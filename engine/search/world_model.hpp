#pragma once
// The online world model of an ASR run (ALGORITHMS.md §8): found objects as merged detection
// hypotheses, the expected objects of the run's categories and what is still missing, and the
// viewports visited with the types searched there.
#include <map>
#include <string>
#include <vector>

#include "engine/geometry/pose.hpp"
#include "engine/ism/ism_model.hpp"
#include "engine/robot/robot_model.hpp"
#include "engine/scene/observation.hpp"

namespace asr::search {

struct WorldModelParameters {
  double instance_separation_m = 0.1;  // wm.instance_separation_m
  int min_count = 1;                   // wm.min_count
  double viewport_filter_m = 0.225;    // wm.viewport_filter_m
  double viewport_filter_rad = geometry::deg_to_rad(15.0);
};

struct Hypothesis {
  geometry::Pose pose;  // running mean
  int count = 0;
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

  // Found hypotheses (count ≥ min_count) as observations, by key then creation order.
  std::vector<scene::ObjectObservation> found_objects() const;
  int found_count(const ism::MemberKey& key) const;
  // Keys with found < expected, with the number still missing.
  std::map<ism::MemberKey, int> missing() const;
  bool all_found() const { return missing().empty(); }

  void record_viewport(Viewport v) { viewports_.push_back(std::move(v)); }
  const std::vector<Viewport>& viewports() const { return viewports_; }
  // The types of `types` not yet searched from a recorded viewport within the filter distance
  // and angle of `view` (§6.11, §9.2).
  std::vector<std::string> not_yet_searched(const geometry::Pose& view,
                                            const std::vector<std::string>& types) const;

 private:
  WorldModelParameters params_;
  std::map<ism::MemberKey, int> expected_;
  std::map<ism::MemberKey, std::vector<Hypothesis>> hypotheses_;
  std::vector<Viewport> viewports_;
};

}  // namespace asr::search
