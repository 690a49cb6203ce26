#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>

#include "storage/import/importers.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {

json cluster(const std::string& type, double x, double y, double z, const json& towards, int n) {
  json out = json::array();
  for (int i = 0; i < n; ++i) {
    const double dx = 0.01 * ((i * 7) % 5 - 2), dy = 0.01 * ((i * 3) % 5 - 2);
    out.push_back({{"type", type},
                   {"id", ""},
                   {"pose", {{"position", {x + dx, y + dy, z}}, {"orientation", {1, 0, 0, 0}}}},
                   {"lines_of_sight", {{{"direction", towards}, {"active", true}}}}});
  }
  return out;
}

}  // namespace

TEST_CASE("next-best-view over HTTP: a cluster ahead, then invalidation moves it on",
          "[http][nbv]") {
  TestServer s;
  const json preds = cluster("Cup", 2.0, 0.1, 0.8, {-1, 0, 0.3}, 12);
  const json robot = {{"x", 0}, {"y", 0}, {"theta", 0}, {"pan", 0}, {"tilt", 0}};
  auto r = s.post_json("/v1/next-best-view", json{{"predictions", preds}, {"robot", robot}}.dump());
  REQUIRE(r.status == 200);
  const auto j = r.json();
  REQUIRE(j["found"] == true);
  CHECK(j["object_types"] == json({"Cup"}));
  CHECK(j["utility"].get<double>() >= 0.1);
  CHECK(j["rating"].get<double>() > 0);
  CHECK(std::abs(j["configuration"]["pan"].get<double>()) <= 20 * M_PI / 180 + 1e-9);
  // Invalidate with the returned view: lines go, the next view differs or nothing is left.
  auto inv = s.post_json(
      "/v1/next-best-view/invalidate",
      json{{"predictions", preds}, {"view", j["view"]["pose"]}, {"object_types", j["object_types"]}}
          .dump());
  REQUIRE(inv.status == 200);
  CHECK(inv.json()["deactivated"].get<int>() > 0);
  auto next =
      s.post_json("/v1/next-best-view",
                  json{{"predictions", inv.json()["predictions"]}, {"robot", robot}}.dump());
  REQUIRE(next.status == 200);
  if (next.json()["found"] == true) CHECK(next.json()["view"]["pose"] != j["view"]["pose"]);
  // A used view counts against the cloud the same way.
  auto used =
      s.post_json("/v1/next-best-view",
                  json{{"predictions", preds},
                       {"robot", robot},
                       {"used_views", {{{"pose", j["view"]["pose"]}, {"object_types", {"Cup"}}}}}}
                      .dump());
  CHECK(used.json()["found"] == next.json()["found"]);
}

TEST_CASE("next-best-view with the fewest orientations a client may ask for answers",
          "[http][nbv]") {
  // orientation_samples may be 1: a table of one or two orientations, which every position's
  // masked rating and fine bound take one by one.
  TestServer s;
  const json preds = cluster("Cup", 1.2, 0.3, 1.1, {-1, 0, 0}, 12);
  const json robot = {{"x", 0}, {"y", 0}, {"theta", 0}, {"pan", 0}, {"tilt", 0}};
  for (int samples = 1; samples <= 3; ++samples) {
    INFO(samples << " samples");
    const json parameters = {
        {"orientation_samples", samples}, {"tilt_min_deg", -80}, {"tilt_max_deg", 80}};
    auto r = s.post_json(
        "/v1/next-best-view",
        json{{"predictions", preds}, {"robot", robot}, {"parameters", parameters}}.dump());
    REQUIRE(r.status == 200);
    CHECK(r.json()["found"].is_boolean());
  }
  CHECK(s.get("/livez").status == 200);
}

TEST_CASE("next-best-view: bad inputs are 422, nothing to see is found:false", "[http][nbv]") {
  TestServer s;
  const json robot = {{"x", 0}, {"y", 0}, {"theta", 0}};
  const json preds = cluster("Cup", 2.0, 0.0, 0.8, {-1, 0, 0.3}, 3);
  CHECK(s.post_json("/v1/next-best-view",
                    json{{"predictions", json::array()}, {"robot", robot}}.dump())
            .json()["pointer"] == "/predictions");
  CHECK(
      s.post_json(
           "/v1/next-best-view",
           R"({"predictions":[{"type":"Cup","pose":{"position":[NaN,0,0],"orientation":[1,0,0,0]}}],"robot":{"x":0,"y":0,"theta":0}})")
          .status == 400);
  CHECK(s.post_json("/v1/next-best-view",
                    json{{"predictions", preds},
                         {"robot", robot},
                         {"parameters", {{"tilt_min_deg", 30}, {"tilt_max_deg", -30}}}}
                        .dump())
            .status == 422);
  CHECK(
      s.post_json(
           "/v1/next-best-view",
           json{{"predictions", preds}, {"robot", robot}, {"parameters", {{"fovx_deg", 0}}}}.dump())
          .json()["pointer"] == "/parameters/fovx_deg");
  CHECK(s.post_json("/v1/next-best-view", json{{"predictions", preds}}.dump()).json()["pointer"] ==
        "/robot");
  // An environment the body names but the database lacks: its mistake, at its pointer.
  const auto unknown_env =
      s.post_json("/v1/next-best-view",
                  json{{"predictions", preds}, {"robot", robot}, {"environment", "nope"}}.dump());
  CHECK(unknown_env.status == 422);
  CHECK(unknown_env.json()["pointer"] == "/environment");
  // Lines facing away from every reachable camera position: nothing to see.
  const json away = cluster("Cup", 2.0, 0.0, 0.2, {0, 0, -1}, 3);
  auto r = s.post_json("/v1/next-best-view", json{{"predictions", away}, {"robot", robot}}.dump());
  REQUIRE(r.status == 200);
  CHECK(r.json()["found"] == false);
  CHECK(r.json()["reason"].is_string());
}

TEST_CASE("the lab map prunes: no returned position in an occupied or unknown cell",
          "[http][nbv]") {
  TempDir dir;
  const std::string db = dir.file("lab.sqlite");
  const std::string yaml = asr_ros_data("environment/map_labor_manual_rearranged_anteroom.yaml");
  REQUIRE(std::system((std::string(ASR_SERVER_BIN) + " import --db " + db + " --environment lab " +
                       yaml + " > /dev/null")
                          .c_str()) == 0);
  const auto grid = asr::storage::load_ros_map(yaml);
  TestServer s({"--db", db});
  const json robot = {{"x", -1.1},
                      {"y", -0.34},
                      {"theta", 110 * M_PI / 180},
                      {"pan", 0},
                      {"tilt", -35 * M_PI / 180}};
  // Predictions around the story_1 table (the Cup of worlds/story_1.xml), facing the room.
  int found = 0;
  for (const auto& towards : {json{0.3, -1, 0.5}, json{1, 0, 0.5}, json{-1, -1, 0.5}}) {
    const json preds = cluster("Cup", -1.29, 0.73, 0.756, towards, 15);
    auto r =
        s.post_json("/v1/next-best-view",
                    json{{"predictions", preds}, {"robot", robot}, {"environment", "lab"}}.dump());
    REQUIRE(r.status == 200);
    const auto j = r.json();
    if (j["found"] != true) continue;
    ++found;
    const double cx = j["view"]["pose"]["position"][0], cy = j["view"]["pose"]["position"][1];
    const double bx = j["configuration"]["x"], by = j["configuration"]["y"];
    const auto camera_cell = grid.value_at(cx, cy);
    const auto base_cell = grid.value_at(bx, by);
    REQUIRE(camera_cell);
    REQUIRE(base_cell);
    CHECK(*camera_cell == 0);
    CHECK(*base_cell == 0);
  }
  CHECK(found >= 1);
}
