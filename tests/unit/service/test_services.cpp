// The application services without a server: real SQLite files, real recordings, no HTTP.
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <thread>

#include "engine/common/error.hpp"
#include "engine/scene/object_type.hpp"
#include "server/api/session_codec.hpp"
#include "server/api/session_record.hpp"
#include "server/service/compute_service.hpp"
#include "server/service/references.hpp"
#include "server/service/session_manager.hpp"
#include "storage/database.hpp"
#include "storage/import/importers.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"
#include "storage/session_store.hpp"
#include "tests/support/temp_dir.hpp"

using namespace asr;
using namespace asr::server;
using nlohmann::json;

namespace {

std::string data(const std::string& rel) {
  return std::string(ASR_SOURCE_DIR) + "/data/" + rel;
}

// story_1: its recording (four categories with models), the world and the map.
void import_story(storage::Database& db) {
  auto c = db.acquire();
  storage::ImportOptions none;
  storage::import_path(*c, data("asr-ros/recordings/story_1.sqlite"), none);
  storage::ImportOptions world;
  world.environment = "story_1";
  storage::import_path(*c, data("asr-ros/worlds/story_1.xml"), world);
  storage::import_path(*c, data("asr-ros/environment/map_labor_manual_rearranged_anteroom.yaml"),
                       world);
}

}  // namespace

TEST_CASE(
    "the compute service selects models, names the rotation-invariant types and the "
    "lines of sight",
    "[service]") {
  test::TempDir dir;
  storage::Database db(dir.file("asr.sqlite"));
  import_story(db);
  RecognizerCache recognizers;
  ComputeService compute(db, recognizers);
  std::vector<std::string> with_model;
  {
    auto c = db.acquire();
    for (const auto& s : storage::list_categories(*c))
      if (s.has_model) with_model.push_back(s.name);
    storage::create_category(*c, "empty", "");
    scene::ObjectTypeInfo cup;
    cup.type = "Cup";
    cup.lines_of_sight = std::vector<Eigen::Vector3d>{Eigen::Vector3d::UnitZ()};
    cup.rotation_invariant = true;
    storage::put_object_type(*c, cup);
  }
  REQUIRE(with_model.size() >= 2);
  const auto all = compute.models({});
  REQUIRE(all.size() == with_model.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    CHECK(all[i].first == with_model[i]);
    CHECK(all[i].second != nullptr);
  }
  const auto two = compute.models({with_model[1], with_model[0]});  // in the order asked
  CHECK(two.at(0).first == with_model[1]);
  CHECK(two.at(1).first == with_model[0]);
  CHECK(two.at(0).second == all.at(1).second);                             // compiled once, shared
  CHECK_THROWS_AS(compute.models({"no_such_category"}), InvalidArgument);  // a 422 at /categories/0
  CHECK_THROWS_AS(compute.models({"empty"}), Conflict);

  const auto lines = compute.lines_of_sight({"Cup", "NeverSeen"});
  REQUIRE(lines.at("Cup").size() == 1);
  CHECK(lines.at("Cup")[0].isApprox(Eigen::Vector3d::UnitZ()));
  CHECK(lines.at("NeverSeen").size() == scene::default_lines_of_sight().size());
  const auto invariant = compute.rotation_invariant_types();
  CHECK(std::find(invariant.begin(), invariant.end(), "Cup") != invariant.end());
}

namespace {

// A session spec built in code, no request: the simulated MILD or a client-driven robot.
SessionSpec story_spec(robot_adapters::AdapterKind robot, int max_views) {
  SessionSpec spec;
  spec.environment = "story_1";
  spec.robot.kind = robot;
  if (robot == robot_adapters::AdapterKind::Sim) spec.robot.start = robot::RobotConfiguration{};
  spec.config.limits.max_views = max_views;
  spec.config.seed = 3;
  return spec;
}

// The session service with the API's record codec (events written as their message).
SessionManager make_sessions(storage::Database& db, RecognizerCache& recognizers,
                             SessionLimits limits = {}) {
  return SessionManager(db, recognizers, limits,
                        session_codec([](const storage::SessionEventRow& e) { return e.message; }));
}

std::string state_text(const SessionState& s) {
  return write_session_state(s).dump();
}

// The same without the compute times (a replay computes again, in its own time).
std::string replayed_text(const SessionState& s) {
  auto j = write_session_state(s);
  j["statistics"].erase("compute_ms");
  return j.dump();
}

}  // namespace

TEST_CASE(
    "the session service runs without a server: limits are typed errors, a step's waiter "
    "wakes on the robot's command",
    "[service]") {
  test::TempDir dir;
  storage::Database db(dir.file("asr.sqlite"));
  import_story(db);
  RecognizerCache recognizers;
  SessionLimits limits;
  limits.max_running_sessions = 1;
  auto sessions = make_sessions(db, recognizers, limits);
  const auto spec = story_spec(robot_adapters::AdapterKind::External, 3);
  const std::string id = sessions.create(spec, "{}").id;
  const std::string other = sessions.create(spec, "{}").id;
  // A step of a client-driven robot returns as soon as the robot waits for the client (its
  // first command asks where the robot is), not after a poll or a timeout.
  const auto t0 = std::chrono::steady_clock::now();
  const SessionView stepped = sessions.step(id);
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE(stepped.pending.has_value());
  CHECK(stepped.pending->kind == robot_adapters::CommandKind::State);
  CHECK(stepped.running);
  CHECK(waited < 30.0);  // the step's own limit is 60 s
  CHECK(sessions.running() == 1);
  // At the limit of running sessions: a typed error, no HTTP status.
  CHECK_THROWS_AS(sessions.run(other), TooManyRunning);
  CHECK_THROWS_AS(sessions.robot_result(id, "no-such-command", nlohmann::json::object()), Conflict);
  const SessionView cancelled = sessions.cancel(id);
  CHECK(cancelled.state.outcome == search::Outcome::Aborted);
  CHECK(cancelled.state.reason == "cancelled");
  CHECK_THROWS_AS(sessions.summary("no-such-session"), NotFound);
}

TEST_CASE(
    "a session's record holds its spec and state: read back after a restart it shows what the "
    "live session showed, and a request without categories keeps the ones it was created with",
    "[service]") {
  test::TempDir dir;
  storage::Database db(dir.file("asr.sqlite"));
  import_story(db);
  std::string id;
  std::string live;
  {
    RecognizerCache recognizers;
    auto sessions = make_sessions(db, recognizers);
    id = sessions.create(story_spec(robot_adapters::AdapterKind::Sim, 4), R"({"seed":3})").id;
    for (int i = 0; i < 6; ++i) sessions.step(id);
    live = state_text(sessions.summary(id).state);
  }
  auto c = db.acquire();
  const auto row = storage::get_session(*c, id);
  REQUIRE(row);
  CHECK(session_record_is_current(*row));
  const auto record = read_session_record(*row);
  REQUIRE(record);
  REQUIRE(record->state);
  CHECK(state_text(*record->state) == live);
  CHECK(record->state->steps == 6);
  // The categories were resolved when it was created: all four of the recording.
  std::vector<std::string> with_model;
  for (const auto& s : storage::list_categories(*c))
    if (s.has_model) with_model.push_back(s.name);
  CHECK(record->spec.categories == with_model);
  CHECK(record->spec.config.limits.max_views == 4);

  // A new server reads it without rebuilding, and a rebuild (replaying the steps) agrees.
  RecognizerCache recognizers;
  auto sessions = make_sessions(db, recognizers);
  const SessionView stored = sessions.summary(id);
  CHECK(state_text(stored.state) == live);
  CHECK(stored.request == R"({"seed":3})");
  CHECK_FALSE(stored.running);
  const SessionView stepped = sessions.step(id);  // rebuilt, then one step more
  CHECK(stepped.state.steps == 7);
}

TEST_CASE(
    "records of version 1 are migrated at start and show the same session, and a row without a "
    "record is rebuilt from its request",
    "[service]") {
  test::TempDir dir;
  storage::Database db(dir.file("asr.sqlite"));
  import_story(db);
  // As a server of version 1 ran it: the sim detected exactly, one detection was enough.
  const std::string request =
      R"({"environment":"story_1","robot":{"adapter":"sim","start":{"x":0,"y":0,"theta":0},)"
      R"("detector":{"preset":"perfect"}},"limits":{"max_views":3},"seed":5,"confirmations":1})";
  std::string v1_id, v0_id, live;
  {
    RecognizerCache recognizers;
    auto sessions = make_sessions(db, recognizers);
    const auto spec = read_session_spec(nlohmann::json::parse(request));
    v1_id = sessions.create(spec, request).id;
    v0_id = sessions.create(spec, request).id;
    for (int i = 0; i < 5; ++i) {
      sessions.step(v1_id);
      sessions.step(v0_id);
    }
    live = state_text(sessions.summary(v1_id).state);
  }
  {
    // What a server of version 1 stored: the resource without id, request, running,
    // interrupted and pending; `resumable` for suspended. And an older one: "{}".
    auto c = db.acquire();
    const auto record = read_session_record(*storage::get_session(*c, v1_id));
    REQUIRE(record);
    nlohmann::json v1 = write_session_state(*record->state);
    v1["resumable"] = record->state->suspended;
    v1["record_version"] = 1;
    storage::set_session_record(*c, v1_id, v1.dump());
    storage::set_session_record(*c, v0_id, "{}");
  }
  RecognizerCache recognizers;
  auto sessions = make_sessions(db, recognizers);
  CHECK(sessions.migrate_records() == 1);  // the one with a state; "{}" is rebuilt when read
  CHECK(sessions.migrate_records() == 0);
  {
    auto c = db.acquire();
    const auto row = storage::get_session(*c, v1_id);
    CHECK(session_record_is_current(*row));
    const auto record = read_session_record(*row);
    REQUIRE(record);
    CHECK(write_session_spec(record->spec) ==
          write_session_spec(read_session_spec(nlohmann::json::parse(request))));
    CHECK(state_text(*record->state) == live);
  }
  CHECK(state_text(sessions.summary(v1_id).state) == live);
  // Rebuilt by replaying: the same spec, seed and steps, the same session.
  const SessionState rebuilt = sessions.summary(v0_id).state;
  CHECK(replayed_text(rebuilt) == replayed_text(sessions.summary(v1_id).state));
  CHECK(rebuilt.statistics.compute_ms.size() > 1);
  CHECK(sessions.step(v1_id).state.steps == 6);
}

TEST_CASE(
    "a record written before version 3 keeps the defaults it ran with: an exact sim detector and "
    "one confirmation",
    "[service]") {
  const std::string request =
      R"({"environment":"e","robot":{"adapter":"sim","start":{"x":0,"y":0,"theta":0}}})";
  storage::SessionRow row;
  row.request = request;
  row.summary = "{}";
  const auto old = read_session_record(row);
  REQUIRE(old);
  CHECK(old->spec.robot.detector.exact());
  CHECK(old->spec.config.world_model.confirmations == 1);
  // Version 2, the spec as its server wrote it (no detector then, no confirmations).
  nlohmann::json spec = write_session_spec(read_session_spec(nlohmann::json::parse(request)));
  spec["robot"].erase("detector");
  spec.erase("confirmations");
  row.summary = nlohmann::json{{"record_version", 2}, {"spec", spec}, {"state", nullptr}}.dump();
  const auto v2 = read_session_record(row);
  REQUIRE(v2);
  CHECK(v2->spec.robot.detector.exact());
  CHECK(v2->spec.config.world_model.confirmations == 1);
  CHECK_FALSE(session_record_is_current(row));
  // Today's request: the original's detector, confirmations left to the robot.
  const SessionSpec now = read_session_spec(nlohmann::json::parse(request));
  CHECK_FALSE(now.robot.detector.exact());
  CHECK(now.config.world_model.confirmations == 0);
  row.summary = write_session_record({now, std::nullopt});
  CHECK(session_record_is_current(row));
  const auto current = read_session_record(row);
  REQUIRE(current);
  CHECK_FALSE(current->spec.robot.detector.exact());
  CHECK(current->spec.config.world_model.confirmations == 0);
}

TEST_CASE("a session spec reads back from its written form, for every robot adapter", "[service]") {
  const std::vector<std::string> requests = {
      R"({"environment":"e","robot":{"adapter":"sim","start":{"x":1,"y":-2,"theta":0.5}}})",
      R"({"environment":"e","categories":["a","b"],"mode":"direct","seed":77,"rater":"apo",)"
      R"("sample_size":12,"initial_detection":false,"limits":{"max_views":9,)"
      R"("max_robot_seconds":120.5,"max_wall_seconds":30},"required_scenes":[{"category":"a",)"
      R"("min_confidence":0.4},{"categories":["a","b"]}],)"
      R"("robot":{"adapter":"http","url":"http://127.0.0.1:9/robot","timeout_s":2.5,"retries":4}})",
      R"({"environment":"e","robot":{"adapter":"external","timeout_s":60}})",
  };
  for (const auto& text : requests) {
    INFO(text);
    const SessionSpec spec = read_session_spec(nlohmann::json::parse(text));
    const nlohmann::json written = write_session_spec(spec);
    const SessionSpec back = read_session_spec(written);
    CHECK(write_session_spec(back) == written);
    CHECK(back.config.seed == spec.config.seed);
    CHECK(back.config.mode == spec.config.mode);
    CHECK(back.config.limits.max_robot_seconds == spec.config.limits.max_robot_seconds);
    CHECK(back.config.required_scenes.size() == spec.config.required_scenes.size());
    CHECK(back.robot.kind == spec.robot.kind);
    CHECK(back.robot.url == spec.robot.url);
    CHECK(back.robot.timeout_s == spec.robot.timeout_s);
    CHECK(back.robot.retries == spec.robot.retries);
    CHECK(back.categories == spec.categories);
  }
  CHECK_THROWS_AS(read_session_spec(nlohmann::json::parse(
                      R"({"environment":"e","categories":[],"robot":{"adapter":"external"}})")),
                  InvalidArgument);
}

TEST_CASE("closest names: equal but for case first, then the nearest by edits, at most three",
          "[service][references]") {
  using server::closest_names;
  const std::vector<std::string> known = {
      "story_1", "story_1_all_in_schrank", "scene_a", "scene_b", "gedeck", "Gedeck_Ende"};
  CHECK(closest_names("story1", known) == std::vector<std::string>{"story_1"});
  CHECK(closest_names("Gedeck", known) == std::vector<std::string>{"gedeck"});
  CHECK(closest_names("scene_c", known) == std::vector<std::string>{"scene_a", "scene_b"});
  CHECK(closest_names("kitchen", known).empty());
  CHECK(closest_names(std::string(300, 's'), known).empty());
  CHECK(closest_names("x", {}).empty());
  // Never more than three, nearest first: one edit before two.
  const std::vector<std::string> many = {"a", "xyz", "abcd", "abc1", "abc2", "abc3"};
  const auto near = closest_names("abc", many);
  CHECK(near.size() == 3);
  CHECK(near == std::vector<std::string>{"abcd", "abc1", "abc2"});
  CHECK(server::unknown_name_detail("environment", "story1", known) ==
        "environment 'story1' not found; did you mean 'story_1'?");
  CHECK(server::unknown_name_detail("environment", "x", {}) ==
        "environment 'x' not found; none exists yet");
}
