#pragma once
// Relation topologies (ALGORITHMS.md §2.5): which pairwise relations between the objects of a
// demonstration an ISM tree models, and the tree a topology stands for. The extremes are the
// star (one object related to every other; one ISM) and the fully meshed topology (every pair).
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/ism/ism_model.hpp"
#include "engine/ism/tracks.hpp"

namespace asr::topology {

// A set of relations between n objects, numbered as the demonstration's tracks (by type, id).
class Topology {
 public:
  explicit Topology(int n = 0);
  static Topology star(int n, int centre);
  static Topology fully_meshed(int n);

  int size() const { return n_; }
  bool has(int a, int b) const;
  void set(int a, int b, bool on);
  int degree(int a) const;
  int relation_count() const;
  // The relations (a < b), ascending.
  std::vector<std::pair<int, int>> relations() const;
  // Every object reachable from every other through the relations.
  bool connected() const;
  // One character per pair ('0'/'1'): equal topologies, equal keys (for memoised costs).
  const std::string& key() const { return bits_; }
  bool operator==(const Topology& o) const { return n_ == o.n_ && bits_ == o.bits_; }

 private:
  std::size_t index(int a, int b) const;
  int n_ = 0;
  std::string bits_;
};

// Which pairs may be related at all: those present together in at least one snapshot (a
// relation needs votes).
std::vector<std::vector<char>> relatable_pairs(const std::vector<ism::Track>& tracks);

struct TopologyTree {
  ism::IsmTree tree;
  int levels = 0;  // ISM levels from the root (a star has 1)
};

// The ISM tree of a topology (§2.5): objects ranked by degree (ties by track order); the top one
// becomes the root's reference and its partners the root's members; then, repeatedly, the
// best-ranked object that is already a member and still has unused relations becomes the
// reference of a child ISM one level down, with those partners as members — a partner already
// placed becomes a leaf there (cycles are cut; a leaf may occur several times). Child ISMs are
// named <category>_sub<k> in the order they are made and stand in their parent for their
// reference. nullopt if the topology is not connected, leaves an object out, or needs more than
// `max_levels` levels.
std::optional<TopologyTree> tree_from_topology(const std::vector<ism::Track>& tracks,
                                               const std::vector<int>& snapshot_index,
                                               const Topology& topology,
                                               const std::string& category, int max_levels);

// The relations any ISM tree models, as pairs of real objects: in every ISM, each member with
// the reference (a child ISM standing for its own reference object, down to a real one). The
// first of each pair sorts first; ascending, without repeats.
std::vector<std::pair<ism::MemberKey, ism::MemberKey>> modelled_relations(const ism::IsmTree& tree);

}  // namespace asr::topology
