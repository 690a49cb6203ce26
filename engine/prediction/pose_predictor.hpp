#pragma once
// Object pose prediction from partial scene instances (ALGORITHMS.md §4; seed §4.5.1,
// Algorithms 18–19): for every missing object, the breadth-first shortest path of ISMs from the
// root to one that has it as a member, then one uniformly drawn vote per ISM composed from the
// instance's reference pose — O(path length) per prediction.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/common/random.hpp"
#include "engine/geometry/pose.hpp"
#include "engine/ism/ism_model.hpp"

namespace asr::prediction {

struct PathStep {
  std::string ism;          // m_i
  ism::MemberKey followed;  // the virtual m_{i+1}, or the object itself in the last ISM
};

class PosePredictor {
 public:
  // Computes and caches the paths of every leaf of the tree.
  explicit PosePredictor(const ism::IsmTree& tree);

  // The shortest path to the key; nullopt if the key is no leaf of the tree.
  const std::vector<PathStep>* path(const ism::MemberKey& key) const;

  // Appends n predictions of `key` from the root reference pose, drawing one vote per ISM of
  // the path uniformly. Adds the number of pose compositions to *compositions.
  void predict(const geometry::Pose& root_reference, const ism::MemberKey& key, int n, Rng& rng,
               std::vector<geometry::Pose>& out, std::size_t* compositions = nullptr) const;

 private:
  const ism::IsmTree& tree_;
  std::map<ism::MemberKey, std::vector<PathStep>> paths_;
};

}  // namespace asr::prediction
