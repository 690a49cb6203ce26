// Prediction accuracy on the bundled recordings, the original trainer against ours in one run:
// for every category, five snapshots are left out of learning in turn; each object of the left-out
// snapshot is dropped, the rest recognized, and the dropped object predicted back (20 predictions,
// seed 1) from the best instance. Reports the fraction within 5 cm and 10 cm and the median error,
// and the goal: ≥ 90 % within 10 cm for every dropped object that has a partner whose offset
// varies < 2 cm over the demonstration.
// Usage: bench_prediction_accuracy [DATA_DIR]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>

#include "server/cli/allocator.hpp"
#include "storage/database.hpp"
#include "storage/import/importers.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"
#include "tests/support/prediction_accuracy.hpp"

using namespace asr;

namespace {

struct Tally {
  std::vector<double> errors;
  int goal_objects = 0, goal_met = 0;  // objects with a stable partner, and those ≥ 90 % in 10 cm
};

Tally evaluate(const scene::Demonstration& demo, const ism::TrainerParameters& trainer,
               const ism::RecognitionParameters& recognition) {
  Tally tally;
  std::map<ism::MemberKey, std::vector<double>> by_object;
  std::map<ism::MemberKey, bool> stable;
  const std::size_t L = demo.snapshots.size();
  for (int k = 0; k < 5 && L > 2; ++k) {
    const std::size_t t = (2 * k + 1) * L / 10;  // at 10 %, 30 %, … 90 % of the demonstration
    for (const auto& d : test::leave_one_out(demo, t, trainer, recognition, 20, 1)) {
      auto& e = by_object[d.key];
      e.insert(e.end(), d.errors_m.begin(), d.errors_m.end());
      if (d.errors_m.empty()) e.insert(e.end(), 20, 1e9);  // nothing recognized: all missed
      stable[d.key] = d.has_stable_partner;
    }
  }
  for (const auto& [key, e] : by_object) {
    tally.errors.insert(tally.errors.end(), e.begin(), e.end());
    if (!stable[key]) continue;
    ++tally.goal_objects;
    tally.goal_met += test::fraction_within(e, 0.10) >= 0.9;
  }
  return tally;
}

void print_row(const std::string& source, const std::string& category, std::size_t objects,
               const Tally& o, const Tally& n) {
  std::printf("| %s | %s | %zu | %.2f / %.2f | %.2f / %.2f | %.3f / %.3f | %d/%d / %d/%d |\n",
              source.c_str(), category.c_str(), objects, test::fraction_within(o.errors, 0.05),
              test::fraction_within(n.errors, 0.05), test::fraction_within(o.errors, 0.10),
              test::fraction_within(n.errors, 0.10), test::median_of(o.errors),
              test::median_of(n.errors), o.goal_met, o.goal_objects, n.goal_met, n.goal_objects);
}

void add(Tally& into, const Tally& t) {
  into.errors.insert(into.errors.end(), t.errors.begin(), t.errors.end());
  into.goal_met += t.goal_met;
  into.goal_objects += t.goal_objects;
}

}  // namespace

int main(int argc, char** argv) {
  asr::server::keep_freed_memory_for_reuse();  // as the server runs
  const std::string data_dir = argc > 1 ? argv[1] : "data";
  ism::TrainerParameters ours;
  ism::TrainerParameters original;
  original.reference_rule = ism::ReferenceRule::Original;
  original.orientation_breaks = false;
  ism::RecognitionParameters recognition;  // defaults (APO, 0.1 m)
  // Every recording in a database of its own (some reuse category names).
  std::vector<std::pair<std::string, scene::Demonstration>> demos;
  for (const char* f : {"story_1.sqlite", "breakfast_merge.sqlite", "office2016.sqlite",
                        "legacy/experiment_2.sqlite", "legacy/smacks_throne.sqlite"}) {
    const auto path = std::filesystem::temp_directory_path() / "asr-bench-accuracy.sqlite";
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + s);
    {
      storage::Database db(path.string());
      auto c = db.acquire();
      const auto r =
          storage::import_asr_ros_database(*c, data_dir + "/asr-ros/recordings/" + f, {});
      storage::import_objects_folder(*c, data_dir + "/asr-ros-objects");
      ours.rotation_invariant_types = storage::rotation_invariant_types(*c);
      for (const auto& cat : r.categories)
        demos.push_back({f, storage::load_category_demonstration(*c, cat)});
    }
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + s);
  }
  recognition.rotation_invariant_types = ours.rotation_invariant_types;

  std::printf(
      "Prediction accuracy, leave one snapshot out (5 per category), every object dropped in "
      "turn, 20 predictions each (seed 1); original trainer vs ours\n\n");
  std::printf(
      "| recording | category | objects | within 5 cm (orig / ours) | within 10 cm (orig / "
      "ours) | median error m (orig / ours) | goal met / objects with a stable partner (orig / "
      "ours) |\n|---|---|---:|---:|---:|---:|---:|\n");
  const auto t0 = std::chrono::steady_clock::now();
  Tally all_o, all_n;
  for (const auto& [file, demo] : demos) {
    const Tally o = evaluate(demo, original, recognition);
    const Tally n = evaluate(demo, ours, recognition);
    std::size_t objects = 0;
    for (const auto& s : demo.snapshots) objects = std::max(objects, s.size());
    print_row(file, demo.category, objects, o, n);
    add(all_o, o);
    add(all_n, n);
  }
  print_row("all recordings", "", 0, all_o, all_n);
  // No bundled recording has a flipping object: a synthetic one (tests/support), whose Jar flips
  // by 180° in the given share of the snapshots and is the original rule's reference.
  for (const auto& [rate, label] :
       {std::pair{0.2, "Jar flips 20 % about x"}, std::pair{0.45, "Jar flips 45 % about x"}}) {
    const auto demo = test::flipping_jar(rate, Eigen::Vector3d::UnitX(), 92, 5);
    print_row("synthetic", label, 4, evaluate(demo, original, recognition),
              evaluate(demo, ours, recognition));
  }
  std::printf("\n(%.0f s)\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return 0;
}
