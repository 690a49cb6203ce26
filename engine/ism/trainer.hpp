#pragma once
// Learning an ISM tree from a demonstration (ALGORITHMS.md §2): tracks, reference choice,
// one vote per member and snapshot, expected max weight, and the agglomerative clustering
// with the direction-relation heuristic that nests rigidly coupled pairs as sub-ISMs
// named <category>_sub<k>.
#include <string>

#include "engine/ism/ism_model.hpp"
#include "engine/scene/observation.hpp"

namespace asr::ism {

struct TrainerParameters {
  bool use_clustering = true;           // false: one star ISM
  double static_break_ratio = 0.01;     // admissible iff breaks < ratio·|C|
  double together_ratio = 0.90;         // pairs present together in fewer snapshots are skipped
  double max_angle_deviation_deg = 45;  // a direction change above this is a break
  double cluster_confidence_min = 0.7;  // clustering stops at or below this confidence
  int skips = 0;                        // train on every (skips+1)-th snapshot
  std::string reference_type;           // optional: the reference of every ISM, if present

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

// Throws Conflict if the demonstration holds no observation; InvalidArgument for bad
// parameters or a category name containing "_sub".
IsmTree learn_tree(const scene::Demonstration& demo, const TrainerParameters& params);

}  // namespace asr::ism
