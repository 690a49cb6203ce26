#pragma once
// Learning an ISM tree from a demonstration (ALGORITHMS.md §2): tracks, reference choice,
// one vote per member and snapshot, expected max weight, and the agglomerative clustering
// with the direction-relation heuristic that nests rigidly coupled pairs as sub-ISMs
// named <category>_sub<k>.
#include <stop_token>
#include <string>
#include <vector>

#include "engine/ism/ism_model.hpp"
#include "engine/scene/observation.hpp"

namespace asr::ism {

// How the reference of an ISM is chosen.
//  - StableOrientation (ours): among the tracks whose orientation relative to the others is
//    stable (spread ≤ stable_orientation_deg, not rotation-invariant), by the original rule;
//    if none is stable, the least spread one.
//  - Original: ALGORITHMS.md §2.1 (highest presence, then smallest movement, then track order).
enum class ReferenceRule { StableOrientation, Original };

struct TrainerParameters {
  std::stop_token stop;                 // learn_tree() throws Cancelled once it is requested
  bool use_clustering = true;           // false: one star ISM
  double static_break_ratio = 0.01;     // admissible iff breaks < ratio·|C|
  double together_ratio = 0.90;         // pairs present together in fewer snapshots are skipped
  double max_angle_deviation_deg = 45;  // a direction change above this is a break
  double cluster_confidence_min = 0.7;  // clustering stops at or below this confidence
  int skips = 0;                        // train on every (skips+1)-th snapshot
  std::string reference_type;           // optional: the reference of every ISM, if present
  ReferenceRule reference_rule = ReferenceRule::StableOrientation;
  double stable_orientation_deg = 20.0;  // see ReferenceRule
  // Ours: the pair heuristic also counts a break when the pair's relative orientation turns by
  // more than max_angle_deviation_deg (for a rotation-invariant member: its axis), so that pairs
  // with a stable relative pose are preferred.
  bool orientation_breaks = true;
  // Ours, optional: flipped orientations (≈180° from the majority against a stable partner) are
  // mapped back onto the majority before learning. Off by default: the model then keeps the votes
  // of flipped snapshots, so that a flipped detection still matches (and a training snapshot still
  // scores 1.0); with stable references the flips no longer reach the predictions anyway.
  bool unfold_flips = false;
  // Types symmetric about their y axis (scene::kSymmetryAxis), sorted. They are references only if
  // no other track can be, and their predicted orientation is canonical (axis kept, the twist
  // taken from the reference).
  std::vector<std::string> rotation_invariant_types;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

// What learning found out about each object of the demonstration.
struct TrackReport {
  MemberKey key;
  double orientation_spread_deg = 0.0;  // see OrientationStability::spread_rad
  int flips = 0;                        // snapshots whose orientation is flipped
  int unfolded = 0;                     // of those, mapped back before learning
  bool rotation_invariant = false;
};

// Throws Conflict if the demonstration holds no observation; InvalidArgument for bad
// parameters or a category name containing "_sub".
IsmTree learn_tree(const scene::Demonstration& demo, const TrainerParameters& params,
                   std::vector<TrackReport>* report = nullptr);

}  // namespace asr::ism
