// Whole ASR runs with the simulated MILD: combined (indirect) search against direct search
// only (the uninformed baseline), same seed and start, per shipped world.
// Usage: bench_sessions [SHARED_DATA_DIR] [max_views]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "engine/search/asr_session.hpp"
#include "robot_adapters/sim/sim_robot.hpp"
#include "server/cli/allocator.hpp"
#include "storage/database.hpp"
#include "storage/environment_store.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/text_numbers.hpp"
#include "storage/model_store.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"

using namespace asr;

namespace {

// The categories' models and demonstrations (moved up by `lift`), owned together.
struct Models {
  std::vector<std::unique_ptr<ism::Recognizer>> recognizers;
  std::vector<std::unique_ptr<prediction::PosePredictor>> predictors;
  std::vector<std::unique_ptr<scene::Demonstration>> demos;
  std::vector<search::CategoryModel> categories;
};

void load_models(storage::Connection& c, const std::vector<std::string>& names, double lift,
                 Models& m) {
  for (const auto& name : names) {
    m.recognizers.push_back(std::make_unique<ism::Recognizer>(storage::load_model(c, name)->tree,
                                                              ism::Compatibility::AsrRos));
    m.predictors.push_back(
        std::make_unique<prediction::PosePredictor>(m.recognizers.back()->tree()));
    m.demos.push_back(
        std::make_unique<scene::Demonstration>(storage::load_category_demonstration(c, name)));
    for (auto& snapshot : m.demos.back()->snapshots) {
      for (auto& o : snapshot) o.pose.position.z() += lift;
    }
    m.categories.push_back(
        {name, m.recognizers.back().get(), m.predictors.back().get(), m.demos.back().get()});
  }
}

// A session run to its end, with the wall time of each scene-recognition step.
struct Run {
  std::unique_ptr<robot_adapters::SimRobot> sim;
  std::unique_ptr<search::AsrSession> session;
  double seconds = 0.0;
  std::vector<double> recognition_ms;
};

Run run_session(const Models& models, const search::SessionConfig& cfg,
                const std::vector<scene::ObjectPlacement>& placements,
                const std::map<std::string, scene::ObjectTypeInfo>& types,
                const robot::RobotConfiguration& start) {
  Run run;
  run.sim = std::make_unique<robot_adapters::SimRobot>(
      placements, types, robot_adapters::SimOptions{}, start, cfg.cost_grid);
  run.session = std::make_unique<search::AsrSession>(models.categories, cfg, *run.sim);
  const auto t0 = std::chrono::steady_clock::now();
  for (bool more = true; more;) {
    const bool recognizing = run.session->state() == search::State::SceneRecognition;
    const auto s0 = std::chrono::steady_clock::now();
    more = run.session->step();
    if (recognizing)
      run.recognition_ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s0).count());
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

double mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

// Runs one session per mode (combined, direct) and prints a table row for each; each twice,
// with incremental recognition (the default) and recognizing from scratch in every step.
void run_modes(const std::string& label, const Models& models, search::SessionConfig cfg,
               const std::vector<scene::ObjectPlacement>& placements,
               const std::map<std::string, scene::ObjectTypeInfo>& types,
               const robot::RobotConfiguration& start) {
  for (auto mode : {search::SearchMode::Combined, search::SearchMode::Direct}) {
    cfg.mode = mode;
    cfg.incremental_recognition = true;
    const Run run = run_session(models, cfg, placements, types, start);
    cfg.incremental_recognition = false;
    const Run scratch = run_session(models, cfg, placements, types, start);
    const auto& session = *run.session;
    const auto& st = session.statistics();
    const bool same = scratch.session->events().size() == session.events().size() &&
                      scratch.session->statistics().views == st.views;
    std::printf(
        "| %s | %s | %s%s%s | %zu/%zu | %d | %.0f | %.1f | %.2f | %zu | %.1f | %.1f | %zu/%zu | "
        "%s |\n",
        label.c_str(), mode == search::SearchMode::Combined ? "combined" : "direct",
        search::outcome_name(session.outcome()), session.reason().empty() ? "" : " ",
        session.reason().c_str(), session.world_model().found_objects().size(), placements.size(),
        st.views, st.robot_seconds, st.distance_m, run.seconds, run.recognition_ms.size(),
        mean(scratch.recognition_ms), mean(run.recognition_ms), st.isms_reused,
        st.isms_reused + st.isms_evaluated, same ? "yes" : "NO");
  }
}

}  // namespace

int main(int argc, char** argv) {
  asr::server::keep_freed_memory_for_reuse();  // as the server runs
  // argv[1]: the folder holding asr-ros/ and asr-ros-objects/ (the repository's data/).
  const std::string data_dir = argc > 1 ? argv[1] : "data";
  const std::string data = data_dir + "/asr-ros";
  const int max_views = argc > 2 ? std::atoi(argv[2]) : 200;
  const std::string db_path =
      (std::filesystem::temp_directory_path() / "asr-bench-sessions.sqlite").string();
  std::filesystem::remove(db_path);
  storage::Database db(db_path);
  auto c = db.acquire();
  storage::import_asr_ros_database(*c, data + "/recordings/story_1.sqlite", {});
  storage::import_bounding_boxes_xml(
      *c, storage::read_file(data + "/worlds/bounding_box_corners.xml", 1 << 20));
  storage::import_objects_folder(*c, data_dir + "/asr-ros-objects");
  const auto map =
      storage::load_ros_map(data + "/environment/map_labor_manual_rearranged_anteroom.yaml");
  std::map<std::string, scene::ObjectTypeInfo> types;
  for (const auto& t : storage::list_object_types(*c)) types[t.type] = t;
  std::vector<std::string> story_1;
  for (const auto& s : storage::list_categories(*c)) story_1.push_back(s.name);
  Models models;
  load_models(*c, story_1, 0.0, models);
  std::printf(
      "ASR sessions with the simulated MILD (story_1 models, simple rater, seed 1, max %d "
      "views)\n\n",
      max_views);
  std::printf(
      "| world | mode | outcome | found | views | robot s | distance m | compute s | recognition "
      "steps | recognition ms / step, from scratch | incremental | ISMs reused | same run |\n"
      "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
  search::SessionConfig base;
  base.limits.max_views = max_views;
  search::apply_object_types(base, types);
  const scene::CostGrid grid(map, base.nbv.occupancy_threshold, base.nbv.robot_radius_m,
                             base.nbv.inflation_m);
  {
    search::SessionConfig cfg = base;
    cfg.recognition.rater = ism::Rater::Simple;
    cfg.required_scenes = {{{"Gedeck_Ende", "gedeck", "Gedeck_Schrank_2", "Spuelkorb_3"}, 0.85}};
    cfg.cost_grid = &grid;
    const robot::RobotConfiguration start{-1.1, -0.34, geometry::deg_to_rad(110), 0,
                                          geometry::deg_to_rad(-35)};
    for (const char* world : {"story_1.xml", "story_1_all_in_schrank.xml"}) {
      const auto placements =
          storage::parse_world_xml(storage::read_file(data + "/worlds/" + world, 1 << 20));
      run_modes(world, models, cfg, placements, types, start);
    }
  }
  // The breakfast worlds (sensor frame, no map): world and demonstrations lifted by the head
  // height so that the robot at the origin stands where the recording camera did.
  storage::import_asr_ros_database(*c, data + "/recordings/breakfast_merge.sqlite", {});
  const double lift = robot::RobotDescription::mild().head_height_m;
  Models breakfast;
  load_models(*c, {"scene_a", "scene_b"}, lift, breakfast);
  for (const auto& [world, category] :
       {std::pair{"scene_a_correct.xml", "scene_a"}, std::pair{"scene_b_correct.xml", "scene_b"}}) {
    auto placements =
        storage::parse_world_xml(storage::read_file(data + "/worlds/" + world, 1 << 20));
    for (auto& o : placements) o.pose.position.z() += lift;
    search::SessionConfig cfg = base;
    cfg.required_scenes = {{{category}, 0.85}};
    run_modes(std::string(world) + " (apo)", breakfast, cfg, placements, types,
              {0, 0, 0, 0, geometry::deg_to_rad(-30)});
  }
  std::filesystem::remove(db_path);
  return 0;
}
