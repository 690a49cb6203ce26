// Next-best-view planning time and quality on the performance scenario of the original
// asr-ros NBV calculator, against an exhaustive baseline in the same run.
// Usage: bench_nbv [DATA_DIR] [repetitions] [exhaustive_hex_radius_m]; ASR_BENCH_CASES=text runs
// only the cases whose name contains it (for profiles).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "engine/nbv/planner.hpp"
#include "server/cli/allocator.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/text_numbers.hpp"

using namespace asr;

namespace {

struct Case {
  std::string name;
  int clusters;
  int per_cluster;
  int types;
  double original_s;  // the original's time per first call on this machine kind (issue), 0 = n/a
};

std::vector<nbv::NbvPrediction> scenario(const Case& c,
                                         const std::vector<Eigen::Vector3d>& lines_object,
                                         std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gx(0, 0.1), gz(0, 0.01);
  const Eigen::Quaterniond q = geometry::from_euler_xyz_deg(-90, 100, 0);
  std::vector<nbv::NbvPrediction> out;
  for (int k = 0; k < c.clusters; ++k) {
    const Eigen::Vector3d centre(3.10 + 0.866 * k, 21.79 - 0.5 * k, 1.32);
    for (int i = 0; i < c.per_cluster; ++i) {
      nbv::NbvPrediction p;
      p.type = c.types == 1 ? "Smacks" : "Type" + std::to_string(k % c.types);
      p.position = centre + Eigen::Vector3d(gx(rng), gx(rng), gz(rng));
      for (const auto& l : lines_object) {
        p.lines.push_back(q * l);
        p.active.push_back(1);
      }
      out.push_back(std::move(p));
    }
  }
  return out;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Plans `req` `reps` times (median) and once as the exhaustive baseline (one step over the
// whole area at `exhaustive_r`, our view rated alongside); prints a table row, returns the
// quality (our view's reward / the exhaustive best's).
double print_row(const Case& c, nbv::NbvRequest req, int reps, double exhaustive_r) {
  // Ours (on the request's pool, and on one thread), and the same refinement rating every
  // position (the search before its bounds), run alternately so that all see the same load;
  // medians.
  nbv::NbvRequest unbounded = req, one_thread = req;
  unbounded.exhaustive = true;
  one_thread.executor = nullptr;
  std::vector<double> times, one_times, all_times;
  nbv::NbvResult ours, alone, all;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    ours = nbv::plan(req);
    times.push_back(ms_since(t0));
    const auto t_one = std::chrono::steady_clock::now();
    alone = nbv::plan(one_thread);
    one_times.push_back(ms_since(t_one));
    const auto t_all = std::chrono::steady_clock::now();
    all = nbv::plan(unbounded);
    all_times.push_back(ms_since(t_all));
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double ours_ms = median(times), one_ms = median(one_times), all_ms = median(all_times);
  const bool same = all.status == ours.status && all.rating == ours.rating &&
                    all.view.is_approx(ours.view, 0.0, 0.0) && alone.rating == ours.rating &&
                    alone.view.is_approx(ours.view, 0.0, 0.0) &&
                    alone.candidates_evaluated == ours.candidates_evaluated;
  nbv::NbvRequest ex = req;
  ex.exhaustive = true;
  ex.parameters.max_iterations = 1;
  ex.parameters.hex_radius_m = exhaustive_r;
  if (ours.found()) ex.extra_views = {ours.view};
  const auto t1 = std::chrono::steady_clock::now();
  const nbv::NbvResult best = nbv::plan(ex);
  const double ex_ms = ms_since(t1);
  const double quality =
      (ours.found() && best.rating > 0) ? best.extra_ratings.at(0) / best.rating : 0.0;
  // One exhaustive step at the refinement's finest grid (its last step's hexagon radius): what
  // the refinement must never cost more than (issue 28; the count is a test, here the time).
  nbv::NbvRequest fine = req;
  fine.exhaustive = true;
  fine.parameters.max_iterations = 1;
  fine.parameters.hex_radius_m =
      std::max(nbv::kMinHexRadiusM,
               req.parameters.hex_radius_m / std::pow(2.0, std::max(0, ours.iterations - 1)));
  // Timed like ours (median) while the repetitions take under 3 s in all; the large rows once.
  nbv::NbvResult finest;
  std::vector<double> fine_times;
  for (double spent = 0; fine_times.size() < static_cast<std::size_t>(reps) && spent < 3000;) {
    const auto t2 = std::chrono::steady_clock::now();
    finest = nbv::plan(fine);
    fine_times.push_back(ms_since(t2));
    spent += fine_times.back();
  }
  std::sort(fine_times.begin(), fine_times.end());
  const double fine_ms = fine_times[fine_times.size() / 2];
  char original[32] = "n/a", ratio[32] = "n/a";
  if (c.original_s > 0) {
    std::snprintf(original, sizeof original, "%.2f", c.original_s);
    std::snprintf(ratio, sizeof ratio, "%.0fx", c.original_s * 1000.0 / ours_ms);
  }
  std::printf(
      "| %s | %zu | %.1f | %.1f | %d | %zu | %.1f | %zu | %s | %s | %s | %.1f | %zu | %.2fx | %.3f "
      "| "
      "%.4f | %.1f | %zu | %.2fx |\n",
      c.name.c_str(), req.predictions.size(), ours_ms, one_ms, ours.iterations,
      ours.candidates_evaluated, all_ms, all.candidates_evaluated, same ? "yes" : "NO", original,
      ratio, ex_ms, best.candidates_evaluated, ex_ms / ours_ms, quality,
      fine.parameters.hex_radius_m, fine_ms, finest.candidates_evaluated, fine_ms / ours_ms);
  return quality;
}

// `per_cluster` predictions of one type around each of the first `clusters` placements of a
// world (σ = 10 cm in x/y, 1 cm in z), the lines of sight turned with the placement.
std::vector<nbv::NbvPrediction> world_clusters(const std::vector<scene::ObjectPlacement>& world,
                                               int clusters, int per_cluster,
                                               const std::vector<Eigen::Vector3d>& lines_object,
                                               std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gx(0, 0.1), gz(0, 0.01);
  std::vector<nbv::NbvPrediction> out;
  for (int k = 0; k < clusters && k < static_cast<int>(world.size()); ++k) {
    const auto& placement = world[static_cast<std::size_t>(k)];
    for (int i = 0; i < per_cluster; ++i) {
      const geometry::Pose pose(
          placement.pose.position + Eigen::Vector3d(gx(rng), gx(rng), gz(rng)),
          placement.pose.orientation);
      out.push_back(nbv::make_prediction(placement.type, "", pose, lines_object, nullptr));
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  asr::server::keep_freed_memory_for_reuse();  // as the server runs
  // argv[1]: the folder holding asr-ros/ and asr-ros-objects/ (the repository's data/).
  const std::string data_dir = argc > 1 ? argv[1] : "data";
  const int reps = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  const double exhaustive_r = argc > 3 ? std::atof(argv[3]) : 0.05;
  const auto lines = storage::parse_lines_of_sight(storage::read_file(
      data_dir + "/asr-ros-objects/textured_objects/Smacks/normals.nv.txt", 1 << 20));
  scene::OccupancyGrid free_map;
  free_map.resolution_m = 0.05;
  free_map.width = 782;   // 39.1 m
  free_map.height = 487;  // 24.35 m
  free_map.cells.assign(static_cast<std::size_t>(free_map.width) * free_map.height, 0);
  nbv::NbvParameters defaults;
  const scene::CostGrid grid(free_map, defaults.occupancy_threshold, defaults.robot_radius_m,
                             defaults.inflation_m);
  robot::RobotConfiguration start;
  start.x = 1.64;
  start.y = 22.73;
  start.theta = geometry::deg_to_rad(-30.8);

  const std::vector<Case> cases = {
      {"1 cluster x 50", 1, 50, 1, 0.62},       {"1 cluster x 400", 1, 400, 1, 1.2},
      {"5 clusters x 200", 5, 200, 1, 3.7},     {"10 clusters x 400", 10, 400, 1, 8.8},
      {"15 clusters x 400", 15, 400, 1, 12.4},  {"5 types, 5 x 400", 5, 400, 5, 0},
      {"10 types, 10 x 1000", 10, 1000, 10, 0},
  };
  std::printf(
      "NBV first call: ours (median of %d) vs the original asr-ros calculator and an exhaustive "
      "baseline\n",
      reps);
  std::printf(
      "(exhaustive: one step over the whole reachable area at hex radius %.3f m, all 217 "
      "orientations;\n",
      exhaustive_r);
  std::printf(
      " ours on the pool of 2 and on one thread (the same view: \"same view\" checks both);\n"
      " unbounded = our refinement rating every position, the baseline of the bounds; candidates = "
      "views rated;\n quality = our view's reward / the exhaustive best, both under the exhaustive "
      "step's normaliser;\n finest grid: one exhaustive step at the hexagon radius of our last "
      "step, median of as many runs as fit in 3 s)\n\n");
  std::printf(
      "| case | predictions | ours ms | ours, one thread ms | iterations | candidates | unbounded "
      "ms | unbounded "
      "candidates | same view | original s | vs original | exhaustive ms | exhaustive candidates | "
      "speed-up vs exhaustive | quality | finest grid m | exhaustive there ms | candidates there "
      "| speed-up there |\n");
  std::printf(
      "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---"
      ":|"
      "\n");
  std::vector<double> qualities;
  ThreadPool two_threads(2);
  const char* only = std::getenv("ASR_BENCH_CASES");
  const auto skipped = [only](const std::string& name) {
    return only && name.find(only) == std::string::npos;
  };
  for (const auto& c : cases) {
    if (skipped(c.name)) continue;
    nbv::NbvRequest req;
    req.predictions = scenario(c, lines, 1);
    req.current = start;
    req.cost_grid = &grid;
    req.executor = &two_threads;  // as the original was measured
    qualities.push_back(print_row(c, std::move(req), reps, exhaustive_r));
  }
  std::sort(qualities.begin(), qualities.end());
  if (!qualities.empty())
    std::printf("\nmedian quality ratio: %.3f\n", qualities[qualities.size() / 2]);

  // The bundled lab map (walls, furniture, unknown space) with clusters at the story_1
  // placements, the robot where the lab's sessions start.
  const std::string data = data_dir + "/asr-ros";
  const auto lab_map =
      storage::load_ros_map(data + "/environment/map_labor_manual_rearranged_anteroom.yaml");
  const scene::CostGrid lab(lab_map, defaults.occupancy_threshold, defaults.robot_radius_m,
                            defaults.inflation_m);
  // Both story_1 worlds: 20 placements on the tables, the shelf and the cupboard.
  auto world = storage::parse_world_xml(storage::read_file(data + "/worlds/story_1.xml", 1 << 20));
  for (const auto& p : storage::parse_world_xml(
           storage::read_file(data + "/worlds/story_1_all_in_schrank.xml", 1 << 20)))
    world.push_back(p);
  robot::RobotConfiguration lab_start;
  lab_start.x = 0.9;
  lab_start.y = -1.04;
  std::printf(
      "\nNBV first call in the bundled lab map (robot at (0.9, -1.04)), clusters of 400 at the "
      "placements of the story_1 worlds\n\n");
  std::printf(
      "| case | predictions | ours ms | ours, one thread ms | iterations | candidates | unbounded "
      "ms | unbounded "
      "candidates | same view | original s | vs original | exhaustive ms | exhaustive candidates | "
      "speed-up vs exhaustive | quality | finest grid m | exhaustive there ms | candidates there "
      "| speed-up there |\n");
  std::printf(
      "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---"
      ":|"
      "\n");
  for (int clusters : {5, 15}) {
    const Case c{"lab map, " + std::to_string(clusters) + " clusters x 400", clusters, 400, 0, 0};
    if (skipped(c.name)) continue;
    nbv::NbvRequest req;
    req.predictions = world_clusters(world, clusters, 400, lines, 1);
    req.current = lab_start;
    req.cost_grid = &lab;
    req.executor = &two_threads;
    print_row(c, std::move(req), reps, exhaustive_r);
  }
  return 0;
}
