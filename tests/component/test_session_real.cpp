// Whole ASR runs with the simulated MILD in the asr-ros worlds.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <iostream>

#include "engine/ism/recognizer.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/search/asr_session.hpp"
#include "robot_adapters/sim/sim_robot.hpp"
#include "storage/database.hpp"
#include "storage/environment_store.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/text_numbers.hpp"
#include "storage/object_type_store.hpp"
#include "tests/support/real_data.hpp"
#include "tests/support/temp_dir.hpp"

using namespace asr;
using asr::test::shared_data;

namespace {

struct World {
  std::vector<scene::ObjectPlacement> objects;
  std::map<std::string, scene::ObjectTypeInfo> types;
  std::optional<scene::OccupancyGrid> map;
};

World load_world(const std::string& world_xml, bool with_map) {
  test::TempDir dir;
  storage::Database db(dir.file("asr.sqlite"));
  auto c = db.acquire();
  storage::import_world_xml(*c, storage::read_file(shared_data(world_xml), 1 << 20), "w");
  storage::import_bounding_boxes_xml(
      *c, storage::read_file(shared_data("worlds/bounding_box_corners.xml"), 1 << 20));
  storage::import_objects_folder(*c, shared_data("objects"));
  World w;
  w.objects = storage::get_environment(*c, "w")->objects;
  for (const auto& t : storage::list_object_types(*c)) w.types[t.type] = t;
  if (with_map)
    w.map =
        storage::load_ros_map(shared_data("environment/map_labor_manual_rearranged_anteroom.yaml"));
  return w;
}

struct Run {
  search::Outcome outcome;
  std::string reason;
  int views;
  std::vector<scene::ObjectObservation> found;
};

Run run_session(const std::string& recordings, const World& w,
                const robot::RobotConfiguration& start, search::SearchMode mode,
                std::vector<search::RequiredScene> required, int max_views,
                double max_robot_seconds = 7200.0) {
  const auto& data = test::load_dataset(recordings);
  std::vector<std::unique_ptr<ism::Recognizer>> recognizers;
  std::vector<std::unique_ptr<prediction::PosePredictor>> predictors;
  std::vector<search::CategoryModel> models;
  for (const auto& [name, tree] : data.imported) {
    recognizers.push_back(std::make_unique<ism::Recognizer>(tree, ism::Compatibility::AsrRos));
    predictors.push_back(std::make_unique<prediction::PosePredictor>(recognizers.back()->tree()));
    models.push_back(
        {name, recognizers.back().get(), predictors.back().get(), &data.demos.at(name)});
  }
  search::SessionConfig cfg;
  cfg.mode = mode;
  // The original ran ASR with the Simple rater (its ROS node passed the rater type as the
  // self-vote-check flag); story 1's predicate (one of four at 0.85) is calibrated on it.
  cfg.recognition.rater = ism::Rater::Simple;
  cfg.required_scenes = std::move(required);
  cfg.limits.max_views = max_views;
  cfg.limits.max_robot_seconds = max_robot_seconds;
  cfg.limits.max_wall_seconds = 600;
  for (const auto& [type, info] : w.types) {
    if (info.lines_of_sight) cfg.lines_by_type[type] = *info.lines_of_sight;
    cfg.nbv.detection_seconds[type] = info.detection_seconds;
  }
  std::optional<nbv::CostGrid> grid;
  if (w.map) {
    grid.emplace(*w.map, cfg.nbv.occupancy_threshold, cfg.nbv.robot_radius_m, cfg.nbv.inflation_m);
    cfg.cost_grid = &*grid;
  }
  robot_adapters::SimRobot sim(w.objects, w.types, {}, start, cfg.cost_grid);
  search::AsrSession session(models, cfg, sim);
  while (session.step()) {
  }
  if (std::getenv("ASR_SESSION_TRACE")) {
    for (const auto& e : session.events()) {
      if (e.kind != "transition")
        std::cerr << e.id << " " << e.kind << " " << e.from_state << " " << e.message << "\n";
    }
  }
  return {session.outcome(), session.reason(), session.statistics().views,
          session.world_model().found_objects()};
}

// Every reported object lies within 5 cm of where the world placed it.
void check_found_where_placed(const Run& r, const World& w) {
  for (const auto& f : r.found) {
    double best = 1e9;
    for (const auto& o : w.objects) {
      if (o.type == f.type && o.instance_id == f.instance_id)
        best = std::min(best, (o.pose.position - f.pose.position).norm());
    }
    CHECK(best < 0.05);
  }
}

}  // namespace

TEST_CASE("story_1: a combined session runs to an outcome; reported objects are where they are",
          "[real][session]") {
  // Known gap (see the issue note): with the default limits the session does not yet reach
  // found_all_objects / found_all_required_scenes in this world; it spends its views on the
  // ~470 weak partial instances of the first recognition.
  const World w = load_world("worlds/story_1.xml", true);
  const robot::RobotConfiguration start{-1.1, -0.34, geometry::deg_to_rad(110), 0,
                                        geometry::deg_to_rad(-35)};
  const auto r =
      run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Combined,
                  {{{"Gedeck_Ende", "gedeck", "Gedeck_Schrank_2", "Spuelkorb_3"}, 0.85}}, 200);
  INFO("outcome " << search::outcome_name(r.outcome) << " " << r.reason << " after " << r.views
                  << " views, " << r.found.size() << " objects");
  CHECK(r.outcome != search::Outcome::None);
  CHECK(r.outcome != search::Outcome::Aborted);
  if (r.outcome == search::Outcome::LimitReached) CHECK(r.reason == "max_views");
  CHECK(r.views <= 200);
  CHECK(r.found.size() >= 8);  // the 7 in view at the start, then more by searching
  check_found_where_placed(r, w);
}

TEST_CASE("a scene in view at the start: found_all_objects after one detection",
          "[real][session]") {
  World w = load_world("worlds/story_1.xml", true);
  const robot::RobotConfiguration start{-1.1, -0.34, geometry::deg_to_rad(110), 0,
                                        geometry::deg_to_rad(-35)};
  // A category made of what the robot sees from the start.
  robot_adapters::SimRobot probe(w.objects, w.types, {}, start);
  const auto seen = probe.detect(
      {"Cup", "PlateDeep", "marker_1", "marker_2", "marker_3", "marker_4", "marker_5"});
  REQUIRE(seen.objects.size() >= 3);
  scene::Demonstration demo;
  demo.category = "visible";
  scene::Snapshot snap;
  for (const auto& d : seen.objects) snap.push_back({d.type, d.instance_id, d.pose, 1.0, 1.0});
  demo.snapshots = {snap, snap};
  const ism::Recognizer rec(ism::learn_tree(demo, {}));
  const prediction::PosePredictor pred(rec.tree());
  search::SessionConfig cfg;
  robot_adapters::SimRobot sim(w.objects, w.types, {}, start);
  search::AsrSession session({{"visible", &rec, &pred, &demo}}, cfg, sim);
  while (session.step()) {
  }
  CHECK(session.outcome() == search::Outcome::FoundAllObjects);
  CHECK(session.statistics().views == 1);
  CHECK(session.scenes().at("visible").confidence == Approx(1.0).margin(1e-6));
  // Every transition was recorded, in order.
  int transitions = 0;
  for (std::size_t i = 0; i < session.events().size(); ++i) {
    CHECK(session.events()[i].id == static_cast<int>(i) + 1);
    transitions += session.events()[i].kind == "transition";
  }
  CHECK(transitions == session.steps());
}

TEST_CASE("each limit ends the run as limit_reached with that limit as reason", "[real][session]") {
  const World w = load_world("worlds/story_1.xml", true);
  const robot::RobotConfiguration start{-1.1, -0.34, geometry::deg_to_rad(110), 0,
                                        geometry::deg_to_rad(-35)};
  const auto r =
      run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Combined, {}, 3);
  CHECK(r.outcome == search::Outcome::LimitReached);
  CHECK(r.reason == "max_views");
  CHECK(r.views == 3);
  const auto d =
      run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Direct, {}, 5);
  CHECK(d.outcome == search::Outcome::LimitReached);
  CHECK(d.views == 5);
}

TEST_CASE("story_1_all_in_schrank: the cupboard setting is found (found_all_required_scenes)",
          "[real][session]") {
  // ALGORITHMS.md §14 §10: requiring {Gedeck_Schrank_2 ≥ 0.85}.
  const World w = load_world("worlds/story_1_all_in_schrank.xml", true);
  const robot::RobotConfiguration start{-1.1, -0.34, geometry::deg_to_rad(110), 0,
                                        geometry::deg_to_rad(-35)};
  const auto r = run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Combined,
                             {{{"Gedeck_Schrank_2"}, 0.85}}, 200);
  INFO("outcome " << search::outcome_name(r.outcome) << " after " << r.views << " views");
  CHECK(r.outcome == search::Outcome::FoundAllRequiredScenes);
  CHECK(r.views < 200);
  check_found_where_placed(r, w);
}

TEST_CASE("an object absent from the world: combined search ends with nowhere_left_to_search",
          "[real][session]") {
  // ALGORITHMS.md §14 §10: with limits high enough, the run ends by itself.
  World w = load_world("worlds/story_1_all_in_schrank.xml", true);
  w.objects.erase(std::remove_if(w.objects.begin(), w.objects.end(),
                                 [](const auto& o) { return o.type == "marker_1"; }),
                  w.objects.end());
  const robot::RobotConfiguration start{-1.1, -0.34, geometry::deg_to_rad(110), 0,
                                        geometry::deg_to_rad(-35)};
  const auto r = run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Combined,
                             {}, 100000, 1e9);
  INFO("outcome " << search::outcome_name(r.outcome) << " " << r.reason << " after " << r.views
                  << " views");
  CHECK(r.outcome == search::Outcome::NowhereLeftToSearch);
  CHECK(r.found.size() == w.objects.size());  // everything that is there was found
  check_found_where_placed(r, w);
}
