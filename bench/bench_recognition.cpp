// Recognition latency on the real asr-ros data: the accumulator with its bounds against the
// brute-force evaluation (every voted pose against every other) in the same run.
// Usage: bench_recognition [SHARED_DATA_DIR] [repetitions]; ASR_BENCH_CASES=text runs only the
// cases whose name contains it.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "engine/common/executor.hpp"
#include "engine/ism/recognizer.hpp"
#include "server/cli/allocator.hpp"
#include "storage/database.hpp"
#include "storage/import/importers.hpp"
#include "storage/model_store.hpp"
#include "storage/scene_store.hpp"

using namespace asr;

namespace {

struct Case {
  std::string name;
  std::vector<const ism::Recognizer*> recognizers;
  scene::Snapshot input;
  double min_confidence = 0.0;  // the acceptance threshold (0: every instance)
};

struct Timing {
  double median_ms = 0, p95_ms = 0;
  std::size_t votes = 0, tests = 0;
  double best = 0;
};

// `together`: the trees side by side (ism::recognize_all, as the server's recognize does), else
// one after the other.
Timing run(const Case& c, bool exhaustive, int reps, Executor* executor = nullptr,
           bool together = false) {
  ism::RecognitionParameters p;
  p.rater = ism::Rater::Simple;
  p.min_confidence = c.min_confidence;
  p.exhaustive = exhaustive;
  p.executor = executor;
  std::vector<double> ms;
  Timing t;
  for (int i = 0; i < reps; ++i) {
    ism::RecognitionStats st;
    double best = 0;
    const auto t0 = std::chrono::steady_clock::now();
    if (together) {
      const auto res = ism::recognize_all(c.recognizers, c.input, p, &st);
      if (!res.empty()) best = res.front().confidence;
    } else {
      for (const auto* r : c.recognizers) {
        const auto res = r->recognize(c.input, p, &st);
        if (!res.empty()) best = std::max(best, res.front().confidence);
      }
    }
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    t.votes = st.votes_cast;
    t.tests = st.support_tests;
    t.best = best;
  }
  std::sort(ms.begin(), ms.end());
  t.median_ms = ms[ms.size() / 2];
  t.p95_ms =
      ms[std::min(ms.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(ms.size())))];
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  asr::server::keep_freed_memory_for_reuse();  // as the server runs
  // argv[1]: the folder holding asr-ros/ and asr-ros-objects/ (the repository's data/).
  const std::string data_dir = argc > 1 ? argv[1] : "data";
  const std::string data = data_dir + "/asr-ros";
  const int reps = argc > 2 ? std::max(1, std::atoi(argv[2])) : 21;
  const std::string db_path =
      (std::filesystem::temp_directory_path() / "asr-bench-recognition.sqlite").string();
  std::filesystem::remove(db_path);
  storage::Database db(db_path);
  auto conn = db.acquire();
  for (const char* f : {"/recordings/story_1.sqlite", "/recordings/breakfast_merge.sqlite",
                        "/recordings/legacy/levels.sqlite"}) {
    storage::import_asr_ros_database(*conn, data + f, {});
  }
  std::map<std::string, std::unique_ptr<ism::Recognizer>> rec;
  std::map<std::string, scene::Demonstration> demo;
  for (const auto& s : storage::list_categories(*conn)) {
    rec[s.name] = std::make_unique<ism::Recognizer>(storage::load_model(*conn, s.name)->tree,
                                                    ism::Compatibility::AsrRos);
    demo[s.name] = storage::load_category_demonstration(*conn, s.name);
  }
  const std::vector<const ism::Recognizer*> story = {rec["Gedeck_Ende"].get(),
                                                     rec["Gedeck_Schrank_2"].get(),
                                                     rec["Spuelkorb_3"].get(), rec["gedeck"].get()};
  std::vector<Case> cases;
  cases.push_back({"story_1 full snapshot (Gedeck_Ende #0) vs 4 trees", story,
                   demo["Gedeck_Ende"].snapshots[0]});
  cases.push_back({"story_1 full snapshot (Gedeck_Schrank_2 #0) vs 4 trees", story,
                   demo["Gedeck_Schrank_2"].snapshots[0]});
  // Only the instances of confidence 0.9 or more: the root ISMs skip what cannot reach it.
  cases.push_back({"story_1 full snapshot (Gedeck_Ende #0) vs 4 trees, min_confidence 0.9", story,
                   demo["Gedeck_Ende"].snapshots[0], 0.9});
  for (std::size_t n : {2u, 4u, 6u}) {
    scene::Snapshot partial(demo["Gedeck_Ende"].snapshots[0].begin(),
                            demo["Gedeck_Ende"].snapshots[0].begin() + static_cast<long>(n));
    cases.push_back(
        {"story_1 partial, " + std::to_string(n) + " objects, vs 4 trees", story, partial});
  }
  cases.push_back({"breakfast scene_a #0 vs 2 trees",
                   {rec["scene_a"].get(), rec["scene_b"].get()},
                   demo["scene_a"].snapshots[0]});
  cases.push_back({"levels: 18 objects, 17-level chain",
                   {rec["pattern0"].get()},
                   demo["pattern0"].snapshots[0]});

  std::printf(
      "Recognition latency (simple rater, bin 0.1 m, 30 deg; median/p95 of %d runs; brute force: 1 "
      "run)\n\n",
      reps);
  std::printf(
      "| case | votes cast | ours median ms | ours p95 ms | on a pool of 2 ms | trees side by side "
      "on it ms | support tests | brute force ms | brute-force tests | speed-up | same best |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
  ThreadPool two_threads(2);  // the pool's caller works too: up to 3 tasks at once
  // ASR_BENCH_CASES=text: only the cases whose name contains it (for profiles).
  const char* only = std::getenv("ASR_BENCH_CASES");
  for (const auto& c : cases) {
    if (only && c.name.find(only) == std::string::npos) continue;
    const Timing ours = run(c, false, reps);
    const Timing pooled = run(c, false, reps, &two_threads);
    const Timing together = run(c, false, reps, &two_threads, true);
    const Timing brute = run(c, true, 1);
    const bool same = std::abs(ours.best - brute.best) < 1e-12 && pooled.best == ours.best &&
                      pooled.tests == ours.tests && together.best == ours.best &&
                      together.tests == ours.tests;
    std::printf("| %s | %zu | %.3f | %.3f | %.3f | %.3f | %zu | %.1f | %zu | %.0fx | %s |\n",
                c.name.c_str(), ours.votes, ours.median_ms, ours.p95_ms, pooled.median_ms,
                together.median_ms, ours.tests, brute.median_ms, brute.tests,
                brute.median_ms / std::max(1e-9, ours.median_ms), same ? "yes" : "NO");
  }
  std::filesystem::remove(db_path);
  return 0;
}
