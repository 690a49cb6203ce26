#pragma once
// The combinatorial trainer (ALGORITHMS.md §2.5): the ISM tree of the cheapest relation
// topology the search finds for a demonstration, with what it cost and how it compared with
// the stars and the fully meshed topology.
#include <functional>
#include <stop_token>
#include <utility>
#include <vector>

#include "engine/common/executor.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/topology/cost.hpp"
#include "engine/topology/search.hpp"

namespace asr::topology {

struct CombinatorialParameters {
  // The tracks as the heuristic builds them: skips and rotation-invariant types (its
  // clustering fields do not apply).
  ism::TrainerParameters tracks;
  CostParameters cost;
  SearchParameters search;
  Executor* executor = nullptr;  // where evaluations run side by side (inline when null)
  std::stop_token stop;          // throws Cancelled once requested

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

struct CombinatorialResult {
  ism::IsmTree tree;
  Topology topology;
  CostTerms terms;
  CostBounds bounds;
  // The relations the tree models, as pairs of objects (the first of each pair sorts first).
  std::vector<std::pair<ism::MemberKey, ism::MemberKey>> relations;
  std::size_t evaluated = 0;
  int steps = 0;
  int levels = 0;
  std::vector<ism::TrackReport> report;
};

// Throws Conflict if the demonstration holds no observation, InvalidArgument for bad
// parameters or when the objects never appear together (no connected topology exists).
CombinatorialResult learn_tree_combinatorial(
    const scene::Demonstration& demo, const CombinatorialParameters& params,
    const std::function<void(const Progress&)>& on_progress = {});

}  // namespace asr::topology
