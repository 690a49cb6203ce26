// Whole ASR runs with the simulated MILD: combined (indirect) search against direct search
// only (the uninformed baseline), same seed and start, per shipped world.
// Usage: bench_sessions [SHARED_DATA_DIR] [max_views]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "engine/search/asr_session.hpp"
#include "robot_adapters/sim/sim_robot.hpp"
#include "storage/database.hpp"
#include "storage/environment_store.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/text_numbers.hpp"
#include "storage/model_store.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"

using namespace asr;

int main(int argc, char** argv) {
  const std::string data = argc > 1 ? argv[1] : "../shared/data/asr-ros";
  const int max_views = argc > 2 ? std::atoi(argv[2]) : 200;
  const std::string db_path =
      (std::filesystem::temp_directory_path() / "asr-bench-sessions.sqlite").string();
  std::filesystem::remove(db_path);
  storage::Database db(db_path);
  auto c = db.acquire();
  storage::import_asr_ros_database(*c, data + "/recordings/story_1.sqlite", {});
  storage::import_bounding_boxes_xml(
      *c, storage::read_file(data + "/worlds/bounding_box_corners.xml", 1 << 20));
  storage::import_objects_folder(*c, data + "/objects");
  const auto map =
      storage::load_ros_map(data + "/environment/map_labor_manual_rearranged_anteroom.yaml");
  std::map<std::string, scene::ObjectTypeInfo> types;
  for (const auto& t : storage::list_object_types(*c)) types[t.type] = t;
  std::vector<std::unique_ptr<ism::Recognizer>> recognizers;
  std::vector<std::unique_ptr<prediction::PosePredictor>> predictors;
  std::vector<std::unique_ptr<scene::Demonstration>> demos;
  std::vector<search::CategoryModel> models;
  for (const auto& s : storage::list_categories(*c)) {
    recognizers.push_back(std::make_unique<ism::Recognizer>(storage::load_model(*c, s.name)->tree,
                                                            ism::Compatibility::AsrRos));
    predictors.push_back(std::make_unique<prediction::PosePredictor>(recognizers.back()->tree()));
    demos.push_back(
        std::make_unique<scene::Demonstration>(storage::load_category_demonstration(*c, s.name)));
    models.push_back(
        {s.name, recognizers.back().get(), predictors.back().get(), demos.back().get()});
  }
  std::printf(
      "ASR sessions with the simulated MILD (story_1 models, simple rater, seed 1, max %d "
      "views)\n\n",
      max_views);
  std::printf(
      "| world | mode | outcome | found | views | robot s | distance m | compute s "
      "|\n|---|---|---|---:|---:|---:|---:|---:|\n");
  for (const char* world : {"story_1.xml", "story_1_all_in_schrank.xml"}) {
    const auto placements =
        storage::parse_world_xml(storage::read_file(data + "/worlds/" + world, 1 << 20));
    for (auto mode : {search::SearchMode::Combined, search::SearchMode::Direct}) {
      search::SessionConfig cfg;
      cfg.mode = mode;
      cfg.limits.max_views = max_views;
      cfg.recognition.rater = ism::Rater::Simple;
      cfg.required_scenes = {{{"Gedeck_Ende", "gedeck", "Gedeck_Schrank_2", "Spuelkorb_3"}, 0.85}};
      search::apply_object_types(cfg, types);
      const nbv::CostGrid grid(map, cfg.nbv.occupancy_threshold, cfg.nbv.robot_radius_m,
                               cfg.nbv.inflation_m);
      cfg.cost_grid = &grid;
      const robot::RobotConfiguration start{-1.1, -0.34, geometry::deg_to_rad(110), 0,
                                            geometry::deg_to_rad(-35)};
      robot_adapters::SimRobot sim(placements, types, {}, start, &grid);
      search::AsrSession session(models, cfg, sim);
      const auto t0 = std::chrono::steady_clock::now();
      while (session.step()) {
      }
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const auto& st = session.statistics();
      std::printf("| %s | %s | %s%s%s | %zu/%zu | %d | %.0f | %.1f | %.2f |\n", world,
                  mode == search::SearchMode::Combined ? "combined" : "direct",
                  search::outcome_name(session.outcome()), session.reason().empty() ? "" : " ",
                  session.reason().c_str(), session.world_model().found_objects().size(),
                  placements.size(), st.views, st.robot_seconds, st.distance_m, secs);
    }
  }
  // The breakfast worlds (sensor frame, no map): world and demonstrations lifted by the head
  // height so that the robot at the origin stands where the recording camera did.
  storage::import_asr_ros_database(*c, data + "/recordings/breakfast_merge.sqlite", {});
  const double lift = robot::RobotDescription::mild().head_height_m;
  std::vector<std::unique_ptr<ism::Recognizer>> b_recognizers;
  std::vector<std::unique_ptr<prediction::PosePredictor>> b_predictors;
  std::vector<std::unique_ptr<scene::Demonstration>> b_demos;
  std::vector<search::CategoryModel> b_models;
  for (const char* name : {"scene_a", "scene_b"}) {
    b_recognizers.push_back(std::make_unique<ism::Recognizer>(storage::load_model(*c, name)->tree,
                                                              ism::Compatibility::AsrRos));
    b_predictors.push_back(
        std::make_unique<prediction::PosePredictor>(b_recognizers.back()->tree()));
    b_demos.push_back(
        std::make_unique<scene::Demonstration>(storage::load_category_demonstration(*c, name)));
    for (auto& snapshot : b_demos.back()->snapshots) {
      for (auto& o : snapshot) o.pose.position.z() += lift;
    }
    b_models.push_back(
        {name, b_recognizers.back().get(), b_predictors.back().get(), b_demos.back().get()});
  }
  for (const auto& [world, category] :
       {std::pair{"scene_a_correct.xml", "scene_a"}, std::pair{"scene_b_correct.xml", "scene_b"}}) {
    auto placements =
        storage::parse_world_xml(storage::read_file(data + "/worlds/" + world, 1 << 20));
    for (auto& o : placements) o.pose.position.z() += lift;
    for (auto mode : {search::SearchMode::Combined, search::SearchMode::Direct}) {
      search::SessionConfig cfg;
      cfg.mode = mode;
      cfg.limits.max_views = max_views;
      cfg.required_scenes = {{{category}, 0.85}};
      search::apply_object_types(cfg, types);
      const robot::RobotConfiguration start{0, 0, 0, 0, geometry::deg_to_rad(-30)};
      robot_adapters::SimRobot sim(placements, types, {}, start, nullptr);
      search::AsrSession session(b_models, cfg, sim);
      const auto t0 = std::chrono::steady_clock::now();
      while (session.step()) {
      }
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const auto& st = session.statistics();
      std::printf("| %s (apo) | %s | %s%s%s | %zu/%zu | %d | %.0f | %.1f | %.2f |\n", world,
                  mode == search::SearchMode::Combined ? "combined" : "direct",
                  search::outcome_name(session.outcome()), session.reason().empty() ? "" : " ",
                  session.reason().c_str(), session.world_model().found_objects().size(),
                  placements.size(), st.views, st.robot_seconds, st.distance_m, secs);
    }
  }
  std::filesystem::remove(db_path);
  return 0;
}
