// The application services without a server: real SQLite files, real recordings, no HTTP.
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <thread>

#include "engine/common/error.hpp"
#include "engine/scene/object_type.hpp"
#include "server/service/compute_service.hpp"
#include "server/service/session_manager.hpp"
#include "storage/database.hpp"
#include "storage/import/importers.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"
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
  CHECK(two.at(0).second == all.at(1).second);  // compiled once, shared
  CHECK_THROWS_AS(compute.models({"no_such_category"}), NotFound);
  CHECK_THROWS_AS(compute.models({"empty"}), Conflict);

  const auto lines = compute.lines_of_sight({"Cup", "NeverSeen"});
  REQUIRE(lines.at("Cup").size() == 1);
  CHECK(lines.at("Cup")[0].isApprox(Eigen::Vector3d::UnitZ()));
  CHECK(lines.at("NeverSeen").size() == scene::default_lines_of_sight().size());
  const auto invariant = compute.rotation_invariant_types();
  CHECK(std::find(invariant.begin(), invariant.end(), "Cup") != invariant.end());
}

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
  SessionManager sessions(db, recognizers, limits,
                          [](const storage::SessionEventRow& e) { return e.message; });
  const json request = {{"environment", "story_1"},
                        {"robot", {{"adapter", "external"}}},
                        {"limits", {{"max_views", 3}}},
                        {"seed", 3}};
  const std::string id = sessions.create(request)["id"];
  const std::string other = sessions.create(request)["id"];
  // A step of a client-driven robot returns as soon as the robot waits for the client (its
  // first command asks where the robot is), not after a poll or a timeout.
  const auto t0 = std::chrono::steady_clock::now();
  const json stepped = sessions.step(id);
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  INFO(stepped.dump());
  REQUIRE(stepped["pending"].is_object());
  CHECK(stepped["pending"]["kind"] == "state");
  CHECK(waited < 30.0);  // the step's own limit is 60 s
  CHECK(sessions.running() == 1);
  // At the limit of running sessions: a typed error, no HTTP status.
  CHECK_THROWS_AS(sessions.run(other), TooManyRunning);
  sessions.cancel(id);
  CHECK_THROWS_AS(sessions.summary("no-such-session"), NotFound);
}
