// The session matrix: every bundled world × {simple, apo} × seeds 1…5 × two start poses, with the
// default limits. Prints the success rate, median and max views and robot time per world and
// rater, the views spent per found object, and every failure with its reason; then, for the
// default rater, the same matrix with each of our departures from the seed switched off or on,
// our search beside an oracle's and uninformed search, and the matrix under five sensings with
// each world model.
// Usage: bench_session_matrix [DATA_DIR] [WORLD [SEED]]   (only that world's / seed's cells)
// ASR_BENCH_INFORMANTS_ONLY=1 prints the table of our search beside the oracle's alone;
// ASR_BENCH_SENSING_ONLY=1 prints the sensing tables alone (=2: that of world model 2);
// ASR_BENCH_EVERY_RUN=1 lists each run of them (of the departures: each failure, on stderr);
// ASR_BENCH_VARIANTS_ONLY=1 prints the departures alone (=TEXT: those whose name holds TEXT);
// ASR_BENCH_MATRIX_ONLY=1 the first table alone.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "server/cli/allocator.hpp"
#include "tests/support/session_matrix.hpp"

using namespace asr;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Row {
  int runs = 0, successes = 0, false_successes = 0;
  std::vector<double> views, robot_s, per_object, found_error;
  void add(const test::MatrixResult& r) {
    ++runs;
    successes += r.success();
    false_successes += r.false_success();
    found_error.insert(found_error.end(), r.found_error_m.begin(), r.found_error_m.end());
    views.push_back(r.views);
    robot_s.push_back(r.robot_seconds);
    if (!r.new_object_views.empty())
      per_object.push_back(static_cast<double>(r.views) / r.new_object_views.size());
  }
};

const char* rater_name(ism::Rater r) {
  return r == ism::Rater::Simple ? "simple" : "apo";
}

struct Variant {
  const char* name;
  void (*tune)(search::SessionConfig&);
};

const Variant kVariants[] = {
    {"defaults", nullptr},
    {"contradicted instances kept (seed)",
     [](search::SessionConfig& c) { c.drop_contradicted_instances = false; }},
    {"box visibility on", [](search::SessionConfig& c) { c.box_visibility = true; }},
    {"weak instances before demonstrated poses (seed)",
     [](search::SessionConfig& c) { c.weak_instance_confidence = 0.0; }},
    {"prediction factor g = 2", [](search::SessionConfig& c) { c.prediction.factor = 2.0; }},
    {"uninformed positions 0.75 m apart (before)",
     [](search::SessionConfig& c) { c.direct.grid_spacing_m = 0.75; }},
    {"uninformed facing by sectors about the vertical (before)",
     [](search::SessionConfig& c) { c.direct.facing_by_lines = false; }},
    {"uninformed places near a type's demonstrations weighed as any other (before)",
     [](search::SessionConfig& c) { c.direct.demonstrated_weight = 1.0; }},
    {"uninformed places near any demonstration of the type, not only the missing objects' "
     "(before)",
     [](search::SessionConfig& c) { c.direct.demonstrated_missing_objects = false; }},
    {"uninformed places near a type's demonstrations: within 0.5 m",
     [](search::SessionConfig& c) { c.direct.demonstrated_radius_m = 0.5; }},
    {"uninformed places near a type's demonstrations: x10",
     [](search::SessionConfig& c) { c.direct.demonstrated_weight = 10.0; }},
    {"uninformed search alone (mode direct)",
     [](search::SessionConfig& c) { c.mode = search::SearchMode::Direct; }},
    {"uninformed search alone, facing by sectors about the vertical",
     [](search::SessionConfig& c) {
       c.mode = search::SearchMode::Direct;
       c.direct.facing_by_lines = false;
     }},
    {"uninformed search alone, places near a type's demonstrations weighed as any other",
     [](search::SessionConfig& c) {
       c.mode = search::SearchMode::Direct;
       c.direct.demonstrated_weight = 1.0;
     }},
    {"uninformed search alone, both as before",
     [](search::SessionConfig& c) {
       c.mode = search::SearchMode::Direct;
       c.direct.facing_by_lines = false;
       c.direct.demonstrated_weight = 1.0;
     }},
};

double mean(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / v.size();
}

// Each sensing of the noisy matrix over the default rater's cells, with the world model's
// confirmations as `tune` sets them.
void print_sensing(const test::BundledWorlds& bundled, const std::vector<test::MatrixCell>& apo,
                   const char* title, void (*tune)(search::SessionConfig&)) {
  std::vector<test::MatrixCell> cells;
  for (const auto& sensing : test::sensing_variants()) {
    for (auto c : apo) {
      c.sensing = sensing;
      cells.push_back(c);
    }
  }
  std::map<std::pair<std::string, std::string>, Row> rows;
  std::vector<std::string> failures;
  const bool every_run = std::getenv("ASR_BENCH_EVERY_RUN") != nullptr;
  for (const auto& r : test::run_cells(bundled, cells, tune)) {
    rows[{r.cell.world, r.cell.sensing.name}].add(r);
    if (every_run) std::printf("run %s (%s)\n", r.describe().c_str(), r.cell.sensing.name.c_str());
    if (!r.success() || r.false_success()) failures.push_back(r.describe());
  }
  std::printf(
      "\nSensing, %s (default rater; seeds 1-5 x starts; found error = distance of each found "
      "object from its placement)\n\n| world | sensing | success | false successes | median "
      "views | median robot s | found error mean / max (mm) "
      "|\n|---|---|---:|---:|---:|---:|---:|\n",
      title);
  for (const auto& w : bundled.worlds()) {
    for (const auto& sensing : test::sensing_variants()) {
      const auto it = rows.find({w.name, sensing.name});
      if (it == rows.end()) continue;
      const Row& row = it->second;
      const double max_error = row.found_error.empty() ? 0.0
                                                       : *std::max_element(row.found_error.begin(),
                                                                           row.found_error.end());
      std::printf("| %s | %s | %d/%d | %d | %.0f | %.0f | %.1f / %.1f |\n", w.name.c_str(),
                  sensing.name.c_str(), row.successes, row.runs, row.false_successes,
                  median(row.views), median(row.robot_s), 1000 * mean(row.found_error),
                  1000 * max_error);
    }
  }
  std::printf("\nSensing failures and false successes: %zu\n", failures.size());
  for (const auto& f : failures) std::printf("- %s\n", f.c_str());
}

// Our search beside the oracle's (the planner's lower bound) and uninformed search, with a
// perfect detector and the original's, the default world model.
void print_informants(const test::BundledWorlds& bundled,
                      const std::vector<test::MatrixCell>& apo) {
  const auto sensings = test::sensing_variants();
  const test::Informant informants[] = {test::Informant::Ours, test::Informant::Oracle,
                                        test::Informant::Uninformed};
  std::vector<test::MatrixCell> cells;
  for (std::size_t s = 0; s < 2; ++s) {
    for (auto i : informants) {
      for (auto c : apo) {
        c.sensing = sensings[s];
        c.informant = i;
        cells.push_back(c);
      }
    }
  }
  std::map<std::tuple<std::string, std::string, test::Informant>, Row> rows;
  std::vector<std::string> failures;
  for (const auto& r : test::run_cells(bundled, cells)) {
    rows[{r.cell.world, r.cell.sensing.name, r.cell.informant}].add(r);
    if (!r.success() || r.false_success()) failures.push_back(r.describe());
  }
  std::printf(
      "\nOur search, the oracle's and uninformed search (default rater and world model; seeds 1-5 "
      "x starts)\n\n| world | sensing | informant | success | false successes | median views | "
      "median robot s | median views / oracle's |\n|---|---|---|---:|---:|---:|---:|---:|\n");
  for (const auto& w : bundled.worlds()) {
    for (std::size_t s = 0; s < 2; ++s) {
      const auto oracle = rows.find({w.name, sensings[s].name, test::Informant::Oracle});
      for (auto i : informants) {
        const auto it = rows.find({w.name, sensings[s].name, i});
        if (it == rows.end()) continue;
        const Row& row = it->second;
        const double base = oracle == rows.end() ? 0.0 : median(oracle->second.views);
        std::printf("| %s | %s | %s | %d/%d | %d | %.0f | %.0f | %.2f |\n", w.name.c_str(),
                    sensings[s].name.c_str(), std::string(test::kInformantNames.name(i)).c_str(),
                    row.successes, row.runs, row.false_successes, median(row.views),
                    median(row.robot_s), base > 0 ? median(row.views) / base : 0.0);
      }
    }
  }
  std::printf("\nFailures and false successes: %zu\n", failures.size());
  for (const auto& f : failures) std::printf("- %s\n", f.c_str());
}

// The world models the sensing tables compare.
const Variant kWorldModels[] = {
    {"one detection per found object (confirmations 1)",
     [](search::SessionConfig& c) { c.world_model.confirmations = 1; }},
    {"found objects confirmed by a second detection (confirmations 2)",
     [](search::SessionConfig& c) { c.world_model.confirmations = 2; }},
};

// `which`: "1" every world model, otherwise the digits of those to print (1-based: "24").
void print_world_models(const test::BundledWorlds& bundled,
                        const std::vector<test::MatrixCell>& apo, const std::string& which) {
  for (std::size_t i = 0; i < std::size(kWorldModels); ++i) {
    if (which != "1" && which.find(static_cast<char>('1' + i)) == std::string::npos) continue;
    print_sensing(bundled, apo, kWorldModels[i].name, kWorldModels[i].tune);
  }
}

// Our departures from the seed, each on its own, with the default rater.
// `only`: the variants whose name holds it (empty or "1": every one).
void print_variants(const test::BundledWorlds& bundled, const std::vector<test::MatrixCell>& apo,
                    const std::string& only = "") {
  std::printf("\nDepartures from the seed (default rater; success, median views)\n\n| variant |");
  for (const auto& w : bundled.worlds()) std::printf(" %s |", w.name.c_str());
  std::printf("\n|---|");
  for (std::size_t i = 0; i < bundled.worlds().size(); ++i) std::printf("---:|");
  std::printf("\n");
  for (const auto& v : kVariants) {
    if (!only.empty() && only != "1" && std::string(v.name).find(only) == std::string::npos)
      continue;
    std::map<std::string, Row> by_world;
    std::vector<std::string> failures;
    for (const auto& r : test::run_cells(bundled, apo, v.tune)) {
      by_world[r.cell.world].add(r);
      if (!r.success()) failures.push_back(r.describe());
    }
    if (std::getenv("ASR_BENCH_EVERY_RUN")) {
      for (const auto& f : failures) std::fprintf(stderr, "%s: %s\n", v.name, f.c_str());
    }
    std::printf("| %s |", v.name);
    for (const auto& w : bundled.worlds()) {
      const Row& row = by_world[w.name];
      if (row.runs == 0)
        std::printf(" – |");
      else
        std::printf(" %d/%d, %.0f |", row.successes, row.runs, median(row.views));
    }
    std::printf("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  asr::server::keep_freed_memory_for_reuse();  // as the server runs
  const std::string data_dir = argc > 1 ? argv[1] : "data";
  const std::string only = argc > 2 ? argv[2] : "";
  const int only_seed = argc > 3 ? std::atoi(argv[3]) : 0;
  const test::BundledWorlds bundled(data_dir);
  std::vector<test::MatrixCell> cells;
  for (const auto& cell : test::full_matrix(bundled)) {
    if (!only.empty() && cell.world != only) continue;
    if (only_seed > 0 && cell.seed != static_cast<std::uint64_t>(only_seed)) continue;
    cells.push_back(cell);
  }
  std::vector<test::MatrixCell> apo;  // the default rater's cells
  for (const auto& c : cells)
    if (c.rater == search::SessionConfig{}.recognition.rater) apo.push_back(c);
  if (const char* only_sensing = std::getenv("ASR_BENCH_SENSING_ONLY")) {
    print_world_models(bundled, apo, only_sensing);
    return 0;
  }
  if (std::getenv("ASR_BENCH_INFORMANTS_ONLY")) {
    print_informants(bundled, apo);
    return 0;
  }
  if (const char* only_variants = std::getenv("ASR_BENCH_VARIANTS_ONLY")) {
    print_variants(bundled, apo, only_variants);
    return 0;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::map<std::pair<std::string, std::string>, Row> rows;
  std::vector<std::string> failures;
  for (const auto& r : test::run_cells(bundled, cells)) {
    rows[{r.cell.world, rater_name(r.cell.rater)}].add(r);
    if (!r.success()) failures.push_back(r.describe());
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("Session matrix (default limits, simulated MILD without noise; %.0f s)\n\n", secs);
  std::printf(
      "| world | rater | success | median views | max views | median robot s | max robot s | "
      "views per found object (median) |\n|---|---|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& [key, row] : rows) {
    std::printf("| %s | %s | %d/%d | %.0f | %.0f | %.0f | %.0f | %.1f |\n", key.first.c_str(),
                key.second.c_str(), row.successes, row.runs, median(row.views),
                *std::max_element(row.views.begin(), row.views.end()), median(row.robot_s),
                *std::max_element(row.robot_s.begin(), row.robot_s.end()), median(row.per_object));
  }
  std::printf("\nFailures: %zu\n", failures.size());
  for (const auto& f : failures) std::printf("- %s\n", f.c_str());
  if (std::getenv("ASR_BENCH_MATRIX_ONLY")) return 0;

  print_variants(bundled, apo);
  print_informants(bundled, apo);
  print_world_models(bundled, apo, "1");
  return 0;
}
