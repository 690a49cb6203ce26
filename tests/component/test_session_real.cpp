// Whole ASR runs with the simulated MILD in the asr-ros worlds.
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <set>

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
using asr::test::asr_ros_data;
using asr::test::asr_ros_objects;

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
  storage::import_world_xml(*c, storage::read_file(asr_ros_data(world_xml), 1 << 20), "w");
  storage::import_bounding_boxes_xml(
      *c, storage::read_file(asr_ros_data("worlds/bounding_box_corners.xml"), 1 << 20));
  storage::import_objects_folder(*c, asr_ros_objects());
  World w;
  w.objects = storage::get_environment(*c, "w")->objects;
  for (const auto& t : storage::list_object_types(*c)) w.types[t.type] = t;
  if (with_map)
    w.map = storage::load_ros_map(
        asr_ros_data("environment/map_labor_manual_rearranged_anteroom.yaml"));
  return w;
}

struct Run {
  search::Outcome outcome;
  std::string reason;
  int views;
  std::vector<scene::ObjectObservation> found;
  std::vector<std::string> events;  // kind and message of each event but transitions
  std::size_t isms_reused = 0;
  int interrupted = 0;  // steps stopped inside a computation
};

struct RunOptions {
  std::vector<search::RequiredScene> required;
  int max_views = 200;
  double max_robot_seconds = 7200.0;
  std::uint64_t seed = 1;
  ism::Rater rater = ism::Rater::Simple;
  std::set<std::string> categories;  // empty: all
  // Demonstrations moved by this offset (a world moved the same way keeps its meaning).
  Eigen::Vector3d demo_offset = Eigen::Vector3d::Zero();
  bool incremental_recognition = true;
  // Every step is first tried with its stop already requested, then run again unstopped.
  bool interrupt_every_step = false;
  robot_adapters::DetectorModel detector;     // perfect unless set
  std::optional<double> demonstrated_weight;  // the uninformed search's; unset: the default
  bool demonstrated_missing_objects = true;   // the uninformed search's places (its default)
  bool confirm_groups = true;                 // SessionConfig::confirm_groups
};

Run run_session(const std::string& recordings, const World& w,
                const robot::RobotConfiguration& start, search::SearchMode mode,
                const RunOptions& opt) {
  const auto& data = test::load_dataset(recordings);
  std::vector<std::unique_ptr<ism::Recognizer>> recognizers;
  std::vector<std::unique_ptr<prediction::PosePredictor>> predictors;
  std::vector<std::unique_ptr<scene::Demonstration>> demos;
  std::vector<search::CategoryModel> models;
  for (const auto& [name, tree] : data.imported) {
    if (!opt.categories.empty() && !opt.categories.count(name)) continue;
    recognizers.push_back(std::make_unique<ism::Recognizer>(tree, ism::Compatibility::AsrRos));
    predictors.push_back(std::make_unique<prediction::PosePredictor>(recognizers.back()->tree()));
    demos.push_back(std::make_unique<scene::Demonstration>(data.demos.at(name)));
    for (auto& snapshot : demos.back()->snapshots) {
      for (auto& o : snapshot) o.pose.position += opt.demo_offset;
    }
    models.push_back({name, recognizers.back().get(), predictors.back().get(), demos.back().get()});
  }
  search::SessionConfig cfg;
  cfg.seed = opt.seed;
  cfg.mode = mode;
  // The original ran ASR with the Simple rater (its ROS node passed the rater type as the
  // self-vote-check flag); story 1's predicate (one of four at 0.85) is calibrated on it.
  cfg.recognition.rater = opt.rater;
  cfg.required_scenes = opt.required;
  cfg.limits.max_views = opt.max_views;
  cfg.limits.max_robot_seconds = opt.max_robot_seconds;
  cfg.limits.max_wall_seconds = 600;
  cfg.incremental_recognition = opt.incremental_recognition;
  if (opt.demonstrated_weight) cfg.direct.demonstrated_weight = *opt.demonstrated_weight;
  cfg.direct.demonstrated_missing_objects = opt.demonstrated_missing_objects;
  cfg.confirm_groups = opt.confirm_groups;
  search::apply_object_types(cfg, w.types);
  std::optional<scene::CostGrid> grid;
  if (w.map) {
    grid.emplace(*w.map, cfg.nbv.occupancy_threshold, cfg.nbv.robot_radius_m, cfg.nbv.inflation_m);
    cfg.cost_grid = &*grid;
  }
  robot_adapters::SimOptions sim_options;
  sim_options.detector = opt.detector;
  sim_options.seed = opt.seed;
  robot_adapters::SimRobot sim(w.objects, w.types, sim_options, start, cfg.cost_grid);
  search::choose_confirmations(cfg.world_model, sim.capabilities());  // as a session does
  search::AsrSession session(models, cfg, sim);
  std::stop_source stopped;
  stopped.request_stop();
  int interrupted = 0;
  for (bool more = true; more;) {
    if (opt.interrupt_every_step) {
      const std::size_t events = session.events().size();
      const int steps = session.steps();
      const search::State state = session.state();
      more = session.step(stopped.get_token());
      if (!session.interrupted()) continue;
      ++interrupted;
      CHECK(session.events().size() == events);  // the stopped step left nothing behind
      CHECK(session.steps() == steps);
      CHECK(session.state() == state);
    }
    more = session.step();
  }
  if (std::getenv("ASR_SESSION_TRACE")) {
    for (const auto& e : session.events()) {
      if (e.kind != search::EventKind::Transition)
        std::cerr << e.id << " " << search::event_kind_name(e.kind) << " " << e.from_state << " "
                  << e.message << "\n";
    }
  }
  std::vector<std::string> events;
  for (const auto& e : session.events()) {
    if (e.kind != search::EventKind::Transition)
      events.push_back(std::string(search::event_kind_name(e.kind)) + " " + e.message);
  }
  return {session.outcome(),
          session.reason(),
          session.statistics().views,
          session.world_model().found_objects(),
          std::move(events),
          session.statistics().isms_reused,
          interrupted};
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

const robot::RobotConfiguration kStory1Start{-1.1, -0.34, geometry::deg_to_rad(110), 0,
                                             geometry::deg_to_rad(-35)};
const std::vector<search::RequiredScene> kStory1Predicate = {
    {{"Gedeck_Ende", "gedeck", "Gedeck_Schrank_2", "Spuelkorb_3"}, 0.85}};

std::string describe(const Run& r) {
  return std::string(search::outcome_name(r.outcome)) + (r.reason.empty() ? "" : " " + r.reason) +
         " after " + std::to_string(r.views) + " views, " + std::to_string(r.found.size()) +
         " objects";
}

TEST_CASE("story_1: a combined session succeeds within the default limits", "[real][session]") {
  // The knife lies in the dish basket and the second plate at no demonstrated place: no
  // category can reach 0.85 (gedeck stops at 13/16), so success means finding all 11 objects,
  // the last one by uninformed search. Two seeds and both raters.
  const World w = load_world("worlds/story_1.xml", true);
  for (const auto& [seed, rater] : {std::pair{std::uint64_t{1}, ism::Rater::Simple},
                                    std::pair{std::uint64_t{2}, ism::Rater::Apo}}) {
    RunOptions opt;
    opt.required = kStory1Predicate;
    opt.seed = seed;
    opt.rater = rater;
    const auto r = run_session("recordings/story_1.sqlite", w, kStory1Start,
                               search::SearchMode::Combined, opt);
    INFO("seed " << seed << ": " << describe(r));
    CHECK((r.outcome == search::Outcome::FoundAllObjects ||
           r.outcome == search::Outcome::FoundAllRequiredScenes));
    CHECK(r.views <= 200);
    CHECK(r.found.size() == w.objects.size());
    check_found_where_placed(r, w);
  }
}

TEST_CASE(
    "story_1: the uninformed search looks near the missing plate's own demonstrated places first "
    "and finds it, moved off the dish basket, in fewer views than weighing every place alike or "
    "every plate's places",
    "[real][session]") {
  // Both plates are PlateDeep: the one on the table is found at once; the missing one was
  // demonstrated in the dish basket only.
  const World w = load_world("worlds/story_1.xml", true);
  // In front of the table, and at the door across the room.
  const robot::RobotConfiguration door{0.9, -1.04, geometry::deg_to_rad(150), 0,
                                       geometry::deg_to_rad(-20)};
  for (const auto& start : {kStory1Start, door}) {
    RunOptions opt;
    opt.required = kStory1Predicate;
    opt.rater = ism::Rater::Apo;
    const auto own =
        run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Combined, opt);
    RunOptions every_plate = opt;
    every_plate.demonstrated_missing_objects = false;
    const auto every = run_session("recordings/story_1.sqlite", w, start,
                                   search::SearchMode::Combined, every_plate);
    RunOptions alike = opt;
    alike.demonstrated_weight = 1.0;
    const auto plain =
        run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Combined, alike);
    INFO("start (" << start.x << ", " << start.y << "): own places " << describe(own)
                   << "; every plate's " << describe(every) << "; alike " << describe(plain));
    for (const auto* r : {&own, &every, &plain}) REQUIRE(r->found.size() == w.objects.size());
    CHECK(own.views < every.views);
    CHECK(every.views < plain.views);
    check_found_where_placed(own, w);
  }
}

TEST_CASE("story_1: uninformed direct search alone needs more views than combined search",
          "[real][session]") {
  const World w = load_world("worlds/story_1.xml", true);
  RunOptions opt;
  opt.max_views = 1000;
  opt.max_robot_seconds = 1e9;
  const auto combined =
      run_session("recordings/story_1.sqlite", w, kStory1Start, search::SearchMode::Combined, opt);
  const auto direct =
      run_session("recordings/story_1.sqlite", w, kStory1Start, search::SearchMode::Direct, opt);
  INFO("combined: " << describe(combined) << "; direct: " << describe(direct));
  REQUIRE(combined.outcome == search::Outcome::FoundAllObjects);
  // Direct search either gives up without everything or needs more views for it.
  CHECK((direct.found.size() < combined.found.size() || direct.views > combined.views));
  CHECK(direct.outcome != search::Outcome::None);
  check_found_where_placed(direct, w);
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
    transitions += session.events()[i].kind == search::EventKind::Transition;
  }
  CHECK(transitions == session.steps());
}

TEST_CASE("each limit ends the run as limit_reached with that limit as reason", "[real][session]") {
  const World w = load_world("worlds/story_1.xml", true);
  const robot::RobotConfiguration start{-1.1, -0.34, geometry::deg_to_rad(110), 0,
                                        geometry::deg_to_rad(-35)};
  RunOptions opt;
  opt.max_views = 3;
  const auto r =
      run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Combined, opt);
  CHECK(r.outcome == search::Outcome::LimitReached);
  CHECK(r.reason == "max_views");
  CHECK(r.views == 3);
  opt.max_views = 5;
  const auto d =
      run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Direct, opt);
  CHECK(d.outcome == search::Outcome::LimitReached);
  CHECK(d.views == 5);
}

TEST_CASE("story_1_all_in_schrank: the cupboard setting is found (found_all_required_scenes)",
          "[real][session]") {
  // ALGORITHMS.md §14 §10: requiring {Gedeck_Schrank_2 ≥ 0.85}.
  const World w = load_world("worlds/story_1_all_in_schrank.xml", true);
  const robot::RobotConfiguration start{-1.1, -0.34, geometry::deg_to_rad(110), 0,
                                        geometry::deg_to_rad(-35)};
  RunOptions opt;
  opt.required = {{{"Gedeck_Schrank_2"}, 0.85}};
  opt.rater = search::SessionConfig{}.recognition.rater;  // the default (APO)
  const auto r =
      run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Combined, opt);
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
  RunOptions opt;
  opt.max_views = 100000;
  opt.max_robot_seconds = 1e9;
  const auto r =
      run_session("recordings/story_1.sqlite", w, start, search::SearchMode::Combined, opt);
  INFO("outcome " << search::outcome_name(r.outcome) << " " << r.reason << " after " << r.views
                  << " views");
  CHECK(r.outcome == search::Outcome::NowhereLeftToSearch);
  CHECK(r.found.size() == w.objects.size());  // everything that is there was found
  check_found_where_placed(r, w);
}

TEST_CASE("story_1 without the cup (in every category): the run ends by itself",
          "[real][session]") {
  // ALGORITHMS.md §10.3: every category misses an object, so no outcome but exhaustion fits.
  World w = load_world("worlds/story_1.xml", true);
  w.objects.erase(std::remove_if(w.objects.begin(), w.objects.end(),
                                 [](const auto& o) { return o.type == "Cup"; }),
                  w.objects.end());
  RunOptions opt;
  opt.required = kStory1Predicate;
  opt.max_views = 100000;
  opt.max_robot_seconds = 1e9;
  const auto r =
      run_session("recordings/story_1.sqlite", w, kStory1Start, search::SearchMode::Combined, opt);
  INFO(describe(r));
  CHECK(r.outcome == search::Outcome::NowhereLeftToSearch);
  for (const auto& f : r.found) CHECK(f.type != "Cup");
  check_found_where_placed(r, w);
  // The indirect-only mode ends with no_predictions_left instead.
  opt.max_views = 100000;
  const auto i =
      run_session("recordings/story_1.sqlite", w, kStory1Start, search::SearchMode::Indirect, opt);
  INFO(describe(i));
  CHECK(i.outcome == search::Outcome::NoPredictionsLeft);
}

TEST_CASE("breakfast worlds: every placed object is found", "[real][session]") {
  // The breakfast recordings and worlds are in the sensor frame (camera at the origin, x ahead,
  // z up): both are lifted by the MILD's head height so that the robot at the origin looks from
  // where the recording camera stood.
  const Eigen::Vector3d lift(0, 0, robot::RobotDescription::mild().head_height_m);
  // Tilted so that the robot sees part of the scene where the recording camera stood.
  const robot::RobotConfiguration start{0, 0, 0, 0, geometry::deg_to_rad(-30)};
  for (const auto& [world, category] : {std::pair{"worlds/scene_a_correct.xml", "scene_a"},
                                        std::pair{"worlds/scene_b_correct.xml", "scene_b"}}) {
    World w = load_world(world, false);
    for (auto& o : w.objects) o.pose.position += lift;
    RunOptions opt;
    opt.demo_offset = lift;
    opt.rater = ism::Rater::Apo;
    // Both categories: the other scene's objects are missing, so the predicate ends the run.
    opt.required = {{{category}, 0.85}};
    const auto r = run_session("recordings/breakfast_merge.sqlite", w, start,
                               search::SearchMode::Combined, opt);
    INFO(world << ": " << describe(r));
    CHECK(r.outcome == search::Outcome::FoundAllRequiredScenes);
    CHECK(r.found.size() == w.objects.size());
    check_found_where_placed(r, w);
    // Its own category alone: found_all_objects.
    opt.categories = {category};
    opt.required.clear();
    const auto own = run_session("recordings/breakfast_merge.sqlite", w, start,
                                 search::SearchMode::Combined, opt);
    INFO(describe(own));
    CHECK(own.outcome == search::Outcome::FoundAllObjects);
    check_found_where_placed(own, w);
  }
}

TEST_CASE(
    "breakfast worlds under the original's noise: a confirmation that looks back at a place or "
    "aims the head at a group searches every unconfirmed object it counts",
    "[real][session][sensing]") {
  const Eigen::Vector3d lift(0, 0, robot::RobotDescription::mild().head_height_m);
  const robot::RobotConfiguration start{0, 0, 0, 0, geometry::deg_to_rad(-30)};
  int several = 0;
  for (const auto& [world, category] : {std::pair{"worlds/scene_a_correct.xml", "scene_a"},
                                        std::pair{"worlds/scene_b_correct.xml", "scene_b"}}) {
    World w = load_world(world, false);
    for (auto& o : w.objects) o.pose.position += lift;
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      for (const bool groups : {true, false}) {  // each kind of confirmation view
        RunOptions opt;
        opt.demo_offset = lift;
        opt.rater = ism::Rater::Apo;
        opt.required = {{{category}, 0.85}};
        opt.seed = seed;
        opt.detector = robot_adapters::detector_preset(robot_adapters::DetectorPreset::Original);
        opt.confirm_groups = groups;
        const auto r = run_session("recordings/breakfast_merge.sqlite", w, start,
                                   search::SearchMode::Combined, opt);
        INFO(world << " seed " << seed << (groups ? "" : " without groups") << ": " << describe(r));
        CHECK(r.outcome == search::Outcome::FoundAllRequiredScenes);
        check_found_where_placed(r, w);
        // Each confirmation view announces how many unconfirmed objects it looks at; the
        // detection there searches at least as many types (each type stands once here).
        for (std::size_t i = 0; i < r.events.size(); ++i) {
          int announced = 0, searched = 0;
          const char* text = r.events[i].c_str();
          const bool back = std::sscanf(text, "view %*[^:]: back to where %d", &announced) == 1;
          const bool group =
              std::sscanf(text, "view %*[^:]: the head aimed at a group, %d", &announced) == 1;
          if (!back && !group) continue;
          CHECK((groups || !group));
          several += announced >= 2;
          std::size_t j = i + 1;
          while (j < r.events.size() && r.events[j].rfind("detection ", 0) != 0) ++j;
          REQUIRE(j < r.events.size());
          REQUIRE(std::sscanf(r.events[j].c_str(), "detection searched %d", &searched) == 1);
          INFO(r.events[i] << " / " << r.events[j]);
          CHECK(searched >= announced);
        }
      }
    }
  }
  // Objects found together are confirmed together: some confirmation view covers several.
  CHECK(several > 0);
}

TEST_CASE("sessions with incremental recognition run exactly as those recognizing from scratch",
          "[real][session][incremental]") {
  for (const char* world : {"worlds/story_1.xml", "worlds/story_1_all_in_schrank.xml"}) {
    const World w = load_world(world, true);
    RunOptions opt;
    opt.required = {{{"Gedeck_Ende", "gedeck", "Gedeck_Schrank_2", "Spuelkorb_3"}, 0.85}};
    opt.rater = ism::Rater::Apo;
    const auto incremental = run_session("recordings/story_1.sqlite", w, kStory1Start,
                                         search::SearchMode::Combined, opt);
    opt.incremental_recognition = false;
    const auto scratch = run_session("recordings/story_1.sqlite", w, kStory1Start,
                                     search::SearchMode::Combined, opt);
    INFO(world);
    CHECK(incremental.outcome == scratch.outcome);
    CHECK(incremental.views == scratch.views);
    CHECK(incremental.events == scratch.events);  // every recognition's confidences, every view
    CHECK(incremental.isms_reused > 0);
    CHECK(scratch.isms_reused == 0);
  }
}

TEST_CASE("a session step stopped inside its computation runs again whole: the same run",
          "[real][session][stop]") {
  const World w = load_world("worlds/story_1.xml", true);
  RunOptions opt;
  opt.required = {{{"Gedeck_Ende", "gedeck", "Gedeck_Schrank_2", "Spuelkorb_3"}, 0.85}};
  const auto plain =
      run_session("recordings/story_1.sqlite", w, kStory1Start, search::SearchMode::Combined, opt);
  opt.interrupt_every_step = true;
  const auto stopped =
      run_session("recordings/story_1.sqlite", w, kStory1Start, search::SearchMode::Combined, opt);
  CHECK(stopped.interrupted > 10);  // recognition, prediction and planning steps were stopped
  CHECK(stopped.outcome == plain.outcome);
  CHECK(stopped.views == plain.views);
  CHECK(stopped.events == plain.events);
}
