#pragma once
// The cost of a relation topology (ALGORITHMS.md §2.5, with the flaws of the original fixed, §13):
// false positives on generated test sets and recognition work, each normalised between the
// star topologies and the fully meshed one, plus (ours) the error of predicting each object of
// held-out snapshots from the others. Deterministic: counts, not clocks, measure the work.
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <stop_token>
#include <string>
#include <vector>

#include "engine/common/executor.hpp"
#include "engine/ism/recognizer.hpp"
#include "engine/ism/tracks.hpp"
#include "engine/scene/observation.hpp"
#include "engine/topology/topology.hpp"

namespace asr::topology {

struct CostParameters {
  // The defaults: the fastest budget of bench_topology --sweep that learns every bundled
  // category within 60 s on 2 cores with false positives and predictions close to a budget
  // twice as large (docs/PERFORMANCE.md).
  int test_sets = 100;   // generated scenes; the valid ones are those fully meshed accepts
  double accept = 0.99;  // a scene is recognised at this confidence or more
  double alpha = 5.0;    // weight of false positives
  double beta = 1.0;     // weight of recognition work
  // Weight of prediction error (ours; 0 = the original's cost): 3 predicted best on the bundled
  // categories, with fewer false positives in all than 1 (bench_topology --weights).
  double gamma = 3.0;
  int held_out = 10;  // held-out snapshots per fold whose objects are predicted back
  // The evaluations learn from at most this many snapshots (evenly spaced): their work grows
  // with the square of the votes per member. The final tree learns from all of them.
  int evaluation_snapshots = 20;
  int predictions = 3;  // predictions per dropped object
  int max_levels = 3;   // ISM levels a topology's tree may have
  std::uint64_t seed = 1;
  ism::RecognitionParameters recognition;  // bin size and rater of the evaluations
};

// One generated scene (§2.5): every object placed relative to a random anchor at a random
// snapshot, each at the relative pose of a random snapshot it shares with the anchor.
struct TestSet {
  scene::Snapshot objects;
  bool valid = false;  // the fully meshed model accepts it
};
std::vector<TestSet> generate_test_sets(const std::vector<ism::Track>& tracks, int count,
                                        std::uint64_t seed);

struct CostTerms {
  int false_positives = 0;    // invalid test sets accepted
  double work = 0.0;          // mean recognition work per test set (votes + support tests)
  double prediction_m = 0.0;  // mean over objects of the mean prediction error (metres)
  double cost = std::numeric_limits<double>::infinity();  // ∞: beyond a maximum, or no tree
  bool feasible() const { return cost < std::numeric_limits<double>::infinity(); }
};

// The bounds the terms are normalised by, from the stars and the fully meshed topology.
struct CostBounds {
  double fp_min = 0, fp_max = 0, work_min = 0, work_max = 0, prediction_min = 0, prediction_max = 0;
};

class CostModel {
 public:
  // Generates the test sets, learns the fully meshed model to tell the valid ones, and
  // evaluates the stars and the fully meshed topology for the bounds. `executor` runs the
  // evaluations of a batch side by side (inline when null).
  CostModel(std::vector<ism::Track> tracks, std::vector<int> snapshot_index, std::string category,
            CostParameters params, Executor* executor, std::stop_token stop);

  int objects() const { return static_cast<int>(tracks_.size()); }
  const std::vector<ism::Track>& tracks() const { return tracks_; }
  const std::vector<std::vector<char>>& relatable() const { return relatable_; }
  const CostBounds& bounds() const { return bounds_; }
  const std::vector<TestSet>& test_sets() const { return test_sets_; }
  // Topologies evaluated so far (memoised ones count once).
  std::size_t evaluations() const;
  // How many evaluations run side by side.
  std::size_t concurrency() const { return executor_ ? executor_->concurrency() : 1; }

  // The terms of a topology (memoised by its key).
  CostTerms evaluate(const Topology& t);
  // The same for several, side by side on the executor; in the order given.
  std::vector<CostTerms> evaluate(const std::vector<Topology>& ts);
  // The terms of the stars and of the fully meshed topology (computed at construction).
  const std::vector<CostTerms>& star_terms() const { return stars_; }
  const CostTerms& fully_meshed_terms() const { return full_; }
  // The tree of a topology as the cost evaluated it (nullopt: not a tree).
  std::optional<TopologyTree> tree(const Topology& t) const;

 private:
  CostTerms measure(const Topology& t) const;  // unnormalised terms
  double prediction_error(const Topology& t) const;
  double combine(CostTerms& terms) const;

  std::vector<ism::Track> tracks_;
  std::vector<int> snapshot_index_;
  std::string category_;
  CostParameters params_;
  Executor* executor_;
  std::stop_token stop_;
  std::vector<std::vector<char>> relatable_;
  std::vector<TestSet> test_sets_;
  // The folds of the prediction term: tracks learnt without, and the snapshots predicted.
  struct Fold {
    std::vector<ism::Track> train;
    std::vector<int> snapshot_index;
    std::vector<std::size_t> held_out;  // snapshot indices into the full tracks
  };
  std::vector<Fold> folds_;
  CostBounds bounds_;
  std::vector<CostTerms> stars_;
  CostTerms full_;
  mutable std::mutex memo_mutex_;
  std::map<std::string, CostTerms> memo_;
};

}  // namespace asr::topology
