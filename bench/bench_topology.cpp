// Relation-topology optimisation on the bundled recordings (make bench; docs/PERFORMANCE.md):
// per category, side by side in one run with the same seeds, the heuristic trainer, the
// combinatorial one (defaults), the fully meshed topology and the imported original tree —
// relations, ISMs, learning time, false positives on one fixed set of generated invalid scenes,
// recognition time of a full snapshot, and the share of best-instance predictions within 5 and
// 10 cm of a dropped object (every object of held-out snapshots, two folds).
//
// Usage: bench_topology [DATA_DIR] [--sweep | --weights]   (--sweep: learning time and quality
// of the combinatorial trainer for a few evaluation budgets; --weights: for a few cost weights;
// the measurements behind its defaults)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/common/executor.hpp"
#include "engine/common/random.hpp"
#include "engine/ism/recognizer.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/prediction/pose_predictor.hpp"
#include "engine/topology/combinatorial_trainer.hpp"
#include "server/cli/allocator.hpp"
#include "storage/database.hpp"
#include "storage/import/importers.hpp"
#include "storage/model_store.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"

using namespace asr;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::uint64_t kSeed = 7;
constexpr int kHeldOutPerFold = 15;
constexpr int kDrawsPerObject = 5;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The snapshots of `demo` whose index % 2 == parity (parity < 0: all).
scene::Demonstration fold_of(const scene::Demonstration& demo, int parity) {
  scene::Demonstration out{demo.category, {}};
  for (std::size_t s = 0; s < demo.snapshots.size(); ++s) {
    if (parity < 0 || static_cast<int>(s % 2) == parity) out.snapshots.push_back(demo.snapshots[s]);
  }
  return out;
}

// How a kind of tree is made from a demonstration (a fold of it, or all of it).
using Learner = std::function<std::optional<ism::IsmTree>(const scene::Demonstration&)>;

struct Row {
  std::string kind;
  std::size_t relations = 0, isms = 0;
  double learn_s = -1;  // < 0: not learnt here
  int false_positives = 0, invalid = 0;
  double recognition_ms = 0;
  int predicted = 0, within5 = 0, within10 = 0;
  bool cross_validated = true;
};

struct Fixture {
  scene::Demonstration demo;
  std::vector<ism::Track> tracks;  // of all snapshots
  std::vector<topology::TestSet> test_sets;
  std::vector<scene::Snapshot> full_snapshots;  // every object present
  ism::RecognitionParameters recognition;
};

Fixture make_fixture(const scene::Demonstration& demo, const std::vector<std::string>& invariant) {
  Fixture f{demo, ism::build_tracks(demo, 0), {}, {}, {}};
  f.recognition.rotation_invariant_types = invariant;
  std::size_t most = 0;
  for (const auto& s : demo.snapshots) most = std::max(most, s.size());
  for (const auto& s : demo.snapshots) {
    if (s.size() == most && f.full_snapshots.size() < 10) f.full_snapshots.push_back(s);
  }
  // One fixed set of generated scenes; valid are those the fully meshed model accepts.
  f.test_sets = topology::generate_test_sets(f.tracks, 200, kSeed);
  std::vector<int> index(demo.snapshots.size());
  for (std::size_t i = 0; i < index.size(); ++i) index[i] = static_cast<int>(i);
  const auto full = topology::tree_from_topology(
      f.tracks, index, topology::Topology::fully_meshed(static_cast<int>(f.tracks.size())),
      demo.category, 3);
  if (full) {
    const ism::Recognizer r(full->tree);
    for (auto& set : f.test_sets) {
      const auto found = r.recognize(set.objects, f.recognition);
      set.valid = !found.empty() && found.front().confidence >= 0.99;
    }
  }
  return f;
}

void measure_tree(const Fixture& f, const ism::IsmTree& tree, Row& row) {
  row.relations = topology::modelled_relations(tree).size();
  row.isms = tree.isms.size();
  const ism::Recognizer r(tree);
  for (const auto& set : f.test_sets) {
    if (set.valid) continue;
    ++row.invalid;
    const auto found = r.recognize(set.objects, f.recognition);
    row.false_positives += !found.empty() && found.front().confidence >= 0.99;
  }
  std::vector<double> ms;
  for (const auto& s : f.full_snapshots) {
    for (int k = 0; k < 3; ++k) {
      const auto t0 = Clock::now();
      (void)r.recognize(s, f.recognition);
      ms.push_back(seconds_since(t0) * 1e3);
    }
  }
  std::sort(ms.begin(), ms.end());
  row.recognition_ms = ms.empty() ? 0.0 : ms[ms.size() / 2];
}

// Drops each object of held-out snapshots in turn, recognises the rest with `tree` and
// predicts it from the best instance.
void measure_prediction(const Fixture& f, const ism::IsmTree& tree, int parity, Row& row) {
  const ism::Recognizer r(tree);
  const prediction::PosePredictor predictor(r.tree());
  std::vector<std::size_t> held;
  for (std::size_t s = 0; s < f.demo.snapshots.size(); ++s) {
    if (parity < 0 || static_cast<int>(s % 2) == parity) held.push_back(s);
  }
  const std::size_t keep = std::min<std::size_t>(held.size(), kHeldOutPerFold);
  Rng rng(kSeed + static_cast<std::uint64_t>(parity + 1));
  for (std::size_t k = 0; k < keep; ++k) {
    const auto& snapshot = f.demo.snapshots[held[k * held.size() / keep]];
    for (std::size_t o = 0; o < snapshot.size(); ++o) {
      scene::Snapshot rest = snapshot;
      rest.erase(rest.begin() + static_cast<long>(o));
      const ism::MemberKey key{snapshot[o].type, snapshot[o].instance_id};
      std::vector<geometry::Pose> poses;
      const auto found =
          rest.empty() ? std::vector<ism::SceneInstance>{} : r.recognize(rest, f.recognition);
      if (!found.empty() && predictor.path(key))
        predictor.predict(found.front().reference_pose, key, kDrawsPerObject, rng, poses);
      row.predicted += kDrawsPerObject;
      for (const auto& p : poses) {
        const double d = (p.position - snapshot[o].pose.position).norm();
        row.within5 += d <= 0.05;
        row.within10 += d <= 0.10;
      }
    }
  }
}

Row evaluate(const Fixture& f, const std::string& kind, const Learner& learn) {
  Row row{kind};
  const auto t0 = Clock::now();
  const auto tree = learn(f.demo);
  row.learn_s = seconds_since(t0);
  if (!tree) return row;
  measure_tree(f, *tree, row);
  for (int parity = 0; parity < 2; ++parity) {
    const auto fold_tree = learn(fold_of(f.demo, 1 - parity));  // learn on the other snapshots
    if (fold_tree) measure_prediction(f, *fold_tree, parity, row);
  }
  return row;
}

std::optional<ism::IsmTree> tree_of(const scene::Demonstration& demo, const topology::Topology& t) {
  const auto tracks = ism::build_tracks(demo, 0);
  if (static_cast<int>(tracks.size()) != t.size()) return std::nullopt;
  std::vector<int> index(demo.snapshots.size());
  for (std::size_t i = 0; i < index.size(); ++i) index[i] = static_cast<int>(i);
  auto built = topology::tree_from_topology(tracks, index, t, demo.category, 3);
  if (!built) return std::nullopt;
  return std::move(built->tree);
}

void print_row(const std::string& category, std::size_t objects, const Row& r) {
  const double share = r.predicted > 0 ? 100.0 / r.predicted : 0.0;
  std::printf("| %s | %zu | %s%s | %zu | %zu | %s | %d/%d | %.2f | %.0f %% | %.0f %% |\n",
              category.c_str(), objects, r.kind.c_str(), r.cross_validated ? "" : " †", r.relations,
              r.isms, r.learn_s < 0 ? "—" : (std::to_string(r.learn_s).substr(0, 5) + " s").c_str(),
              r.false_positives, r.invalid, r.recognition_ms, r.within5 * share,
              r.within10 * share);
  std::fflush(stdout);
}

topology::CombinatorialParameters defaults(const std::vector<std::string>& invariant,
                                           Executor* pool) {
  topology::CombinatorialParameters p;
  p.tracks.rotation_invariant_types = invariant;
  p.cost.recognition.rotation_invariant_types = invariant;
  p.executor = pool;
  return p;
}

void compare(const std::string& category, const scene::Demonstration& demo,
             const std::optional<ism::IsmTree>& imported, const std::vector<std::string>& invariant,
             Executor* pool) {
  const Fixture f = make_fixture(demo, invariant);
  const std::size_t n = f.tracks.size();
  ism::TrainerParameters heuristic;
  heuristic.rotation_invariant_types = invariant;
  print_row(category, n, evaluate(f, "heuristic", [&](const scene::Demonstration& d) {
              return std::optional(ism::learn_tree(d, heuristic));
            }));
  // The optimiser chooses its topology once, on all snapshots (timed); each fold re-learns
  // that topology's tree from its own snapshots.
  const auto t0 = Clock::now();
  const auto found = topology::learn_tree_combinatorial(demo, defaults(invariant, pool));
  const double optimise_s = seconds_since(t0);
  Row opt = evaluate(f, "optimised",
                     [&](const scene::Demonstration& d) { return tree_of(d, found.topology); });
  opt.learn_s = optimise_s;
  print_row(category, n, opt);
  print_row(category, n, evaluate(f, "fully meshed", [&](const scene::Demonstration& d) {
              return tree_of(d, topology::Topology::fully_meshed(static_cast<int>(n)));
            }));
  if (imported) {
    Row row{"imported"};
    row.cross_validated = false;  // learnt by the original on every snapshot
    measure_tree(f, *imported, row);
    measure_prediction(f, *imported, -1, row);
    print_row(category, n, row);
  }
}

// The optimiser with `p` (timed), its tree measured, its topology's tree re-learnt per fold.
Row optimised_row(const Fixture& f, const topology::CombinatorialParameters& p,
                  const std::string& label) {
  const auto t0 = Clock::now();
  const auto found = topology::learn_tree_combinatorial(f.demo, p);
  Row row{label};
  row.learn_s = seconds_since(t0);
  measure_tree(f, found.tree, row);
  for (int parity = 0; parity < 2; ++parity) {
    if (const auto t = tree_of(fold_of(f.demo, 1 - parity), found.topology))
      measure_prediction(f, *t, parity, row);
  }
  return row;
}

// Learning time and quality of the optimiser for a few evaluation budgets.
void sweep(const std::string& category, const scene::Demonstration& demo,
           const std::vector<std::string>& invariant, Executor* pool) {
  const Fixture f = make_fixture(demo, invariant);
  struct Budget {
    int test_sets, evaluation_snapshots, held_out, max_neighbours;
  };
  for (const Budget b : {Budget{200, 30, 15, 30}, Budget{100, 20, 10, 20}, Budget{100, 20, 10, 30},
                         Budget{60, 12, 8, 20}}) {
    auto p = defaults(invariant, pool);
    p.cost.test_sets = b.test_sets;
    p.cost.evaluation_snapshots = b.evaluation_snapshots;
    p.cost.held_out = b.held_out;
    p.search.max_neighbours = b.max_neighbours;
    print_row(category, f.tracks.size(),
              optimised_row(f, p,
                            "test_sets " + std::to_string(b.test_sets) + ", snapshots " +
                                std::to_string(b.evaluation_snapshots) + ", held out " +
                                std::to_string(b.held_out) + ", neighbours " +
                                std::to_string(b.max_neighbours)));
  }
}

// The cost weights: the original's cost (γ = 0) against ours, and heavier weights on each term.
void weights(const std::string& category, const scene::Demonstration& demo,
             const std::vector<std::string>& invariant, Executor* pool) {
  const Fixture f = make_fixture(demo, invariant);
  struct Weights {
    double alpha, beta, gamma;
  };
  for (const Weights w : {Weights{5, 1, 0}, Weights{5, 1, 1}, Weights{5, 1, 3}, Weights{5, 3, 1},
                          Weights{10, 1, 1}}) {
    auto p = defaults(invariant, pool);
    p.cost.alpha = w.alpha;
    p.cost.beta = w.beta;
    p.cost.gamma = w.gamma;
    char label[80];
    std::snprintf(label, sizeof label, "alpha %g, beta %g, gamma %g", w.alpha, w.beta, w.gamma);
    print_row(category, f.tracks.size(), optimised_row(f, p, label));
  }
}

}  // namespace

int main(int argc, char** argv) {
  asr::server::keep_freed_memory_for_reuse();  // as the server runs
  std::string data_dir = "data";
  bool do_sweep = false, do_weights = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--sweep") == 0)
      do_sweep = true;
    else if (std::strcmp(argv[i], "--weights") == 0)
      do_weights = true;
    else
      data_dir = argv[i];
  }
  ThreadPool pool(2);
  std::printf(
      "\n### Relation topologies: heuristic, optimised, fully meshed, imported (bench_topology%s)"
      "\n\n| category | objects | tree | relations | ISMs | learning | false positives | "
      "recognition ms (full snapshot) | predictions ≤ 5 cm | ≤ 10 cm |\n"
      "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|\n",
      do_sweep     ? " --sweep"
      : do_weights ? " --weights"
                   : "");
  for (const char* file : {"story_1.sqlite", "breakfast_merge.sqlite"}) {
    const auto path = std::filesystem::temp_directory_path() / "asr-bench-topology.sqlite";
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + s);
    storage::Database db(path.string());
    auto c = db.acquire();
    const auto r =
        storage::import_asr_ros_database(*c, data_dir + "/asr-ros/recordings/" + file, {});
    storage::import_objects_folder(*c, data_dir + "/asr-ros-objects");
    const auto invariant = storage::rotation_invariant_types(*c);
    for (const auto& category : r.categories) {
      const auto demo = storage::load_category_demonstration(*c, category);
      if (do_sweep || do_weights) {
        (do_sweep ? sweep : weights)(category, demo, invariant, &pool);
        continue;
      }
      std::optional<ism::IsmTree> imported;
      if (auto rec = storage::load_model(*c, category)) imported = std::move(rec->tree);
      compare(category, demo, imported, invariant, &pool);
    }
  }
  std::printf(
      "\n† learnt by the original on every snapshot: its predictions are not cross-validated.\n"
      "Others: two folds (even, odd snapshots), learn on one, predict each object of %d "
      "snapshots of the other from the best instance, %d draws each; the optimised topology is "
      "chosen once on all snapshots (learning = that search), each fold re-learns its tree.\n",
      kHeldOutPerFold, kDrawsPerObject);
  return 0;
}
