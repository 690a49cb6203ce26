#pragma once
// How stable an object's orientation is relative to the other objects of a demonstration (ours,
// docs/ALGORITHMS.md "Learning that survives ambiguous orientations"). Detectors of near-symmetric
// objects report orientations that flip by about 180° about one axis from snapshot to snapshot;
// a reference with such flips turns every relation hung on it. Per object and partner the
// relative rotations over the common snapshots are compared with their medoid: the spread is
// their 90th-percentile angle to it, and a flip a snapshot more than 90° from it. The trainer
// prefers stable references and can unfold flips (map a flipped orientation back onto the
// majority) before it learns.
#include <optional>
#include <vector>

#include "engine/geometry/pose.hpp"

namespace asr::ism {

struct OrientationTrack {
  std::vector<std::optional<geometry::Pose>> poses;  // one per snapshot
  bool rotation_invariant = false;  // only its symmetry axis (scene::kSymmetryAxis) counts
};

struct OrientationStability {
  // Median over the partners of the 90th-percentile angle of the relative rotation to its
  // medoid (radians); +∞ without a partner sharing ≥ 2 snapshots.
  double spread_rad = 0.0;
  // Flips against the most stable partner: snapshots more than 90° from the medoid, and the
  // rotation (in the object's own frame) that maps such a snapshot back onto the majority:
  // q_corrected = q_flipped ⊗ unflip. Empty when the object does not flip.
  std::vector<std::size_t> flipped_snapshots;
  Eigen::Quaterniond unflip = Eigen::Quaterniond::Identity();
};

// One entry per track. Two tracks alone cannot tell which of them flips: no flips are reported.
std::vector<OrientationStability> analyse_orientations(const std::vector<OrientationTrack>& tracks);

}  // namespace asr::ism
