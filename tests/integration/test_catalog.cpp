#include <catch2/catch.hpp>

#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {
json observation(const std::string& type, const std::string& id, double x) {
  return {{"type", type},
          {"id", id},
          {"pose", {{"position", {x, 0.5, 0.75}}, {"orientation", {0.0, 0.0, 0.0, 2.0}}}}};
}
json demonstration(int snapshots) {
  json snaps = json::array();
  for (int t = 0; t < snapshots; ++t) {
    snaps.push_back(
        {{"objects", {observation("Cup", "1", 0.1 * t), observation("Plate", "", -0.1 * t)}}});
  }
  return {{"snapshots", snaps}, {"source", "test"}};
}
}  // namespace

TEST_CASE("scene categories: create, list, get, conflict, delete", "[http][catalog]") {
  TestServer s;
  auto c = s.post_json("/v1/scene-categories", R"({"name":"breakfast","description":"table"})");
  REQUIRE(c.status == 201);
  CHECK(c.header("location") == "/v1/scene-categories/breakfast");
  CHECK(c.json()["description"] == "table");
  CHECK(c.json()["has_model"] == false);
  CHECK(c.json()["model_source"].is_null());
  CHECK(s.post_json("/v1/scene-categories", R"({"name":"breakfast"})").status == 409);
  s.post_json("/v1/scene-categories", R"({"name":"a b"})");
  auto list = s.get("/v1/scene-categories");
  REQUIRE(list.status == 200);
  REQUIRE(list.json()["scene_categories"].size() == 2);
  CHECK(list.json()["scene_categories"][0]["name"] == "a b");  // sorted by name
  CHECK(s.get("/v1/scene-categories/a%20b").status == 200);
  CHECK(s.del("/v1/scene-categories/breakfast").status == 204);
  CHECK(s.get("/v1/scene-categories/breakfast").status == 404);
  CHECK(s.del("/v1/scene-categories/breakfast").status == 404);
}

TEST_CASE("demonstrations keep snapshot order and round-trip poses", "[http][catalog]") {
  TestServer s;
  REQUIRE(s.post_json("/v1/scene-categories", R"({"name":"setting"})").status == 201);
  auto d = s.post_json("/v1/scene-categories/setting/demonstrations", demonstration(5).dump());
  REQUIRE(d.status == 201);
  const auto id = d.json()["id"].get<long long>();
  CHECK(d.header("location") ==
        "/v1/scene-categories/setting/demonstrations/" + std::to_string(id));
  CHECK(d.json()["snapshot_count"] == 5);
  CHECK(d.json()["observation_count"] == 10);
  auto full = s.get("/v1/scene-categories/setting/demonstrations/" + std::to_string(id));
  REQUIRE(full.status == 200);
  const auto snaps = full.json()["snapshots"];
  REQUIRE(snaps.size() == 5);
  for (int t = 0; t < 5; ++t) {
    CHECK(snaps[t]["index"] == t);
    const auto cup = snaps[t]["objects"][0];
    CHECK(cup["type"] == "Cup");
    CHECK(cup["pose"]["position"][0].get<double>() == Approx(0.1 * t));
    // (0,0,0,2) is normalized to (0,0,0,1); w ≥ 0 on output.
    CHECK(cup["pose"]["orientation"][3].get<double>() == Approx(1.0));
    CHECK(cup["weight"] == 1.0);
    CHECK(snaps[t]["objects"][1]["id"] == "");
  }
  auto cat = s.get("/v1/scene-categories/setting").json();
  CHECK(cat["demonstration_count"] == 1);
  CHECK(cat["snapshot_count"] == 5);
  CHECK(s.get("/v1/scene-categories/setting/demonstrations").json()["demonstrations"].size() == 1);
  CHECK(s.get("/v1/scene-categories/setting/demonstrations/999").status == 404);
  CHECK(s.get("/v1/scene-categories/setting/demonstrations/abc").status == 404);
  CHECK(s.get("/v1/scene-categories/nope/demonstrations").status == 404);
  CHECK(s.post_json("/v1/scene-categories/nope/demonstrations", demonstration(1).dump()).status ==
        404);
  CHECK(s.del("/v1/scene-categories/setting/demonstrations/" + std::to_string(id)).status == 204);
  CHECK(s.get("/v1/scene-categories/setting").json()["snapshot_count"] == 0);
}

TEST_CASE("object types: defaults, replace, delete", "[http][catalog]") {
  TestServer s;
  auto created = s.put_json("/v1/object-types/Cup", R"({"detection_seconds": 2.5})");
  REQUIRE(created.status == 201);
  CHECK(created.json()["lines_of_sight_default"] == true);
  CHECK(created.json()["lines_of_sight"].size() == 9);
  CHECK(created.json()["bounding_box"].size() == 8);
  CHECK(created.json()["detection_seconds"] == 2.5);
  auto replaced =
      s.put_json("/v1/object-types/Cup",
                 R"({"lines_of_sight": [[0, 0, -2], [1, 0, 0]], "rotation_invariant": true})");
  REQUIRE(replaced.status == 200);
  CHECK(replaced.json()["lines_of_sight"].size() == 2);
  CHECK(replaced.json()["lines_of_sight"][0][2] == -1.0);  // normalized
  CHECK(replaced.json()["detection_seconds"] == 3.0);      // a PUT replaces the whole record
  CHECK(s.get("/v1/object-types").json()["object_types"].size() == 1);
  CHECK(s.get("/v1/object-types/Cup").json()["rotation_invariant"] == true);
  CHECK(s.del("/v1/object-types/Cup").status == 204);
  CHECK(s.get("/v1/object-types/Cup").status == 404);
}

TEST_CASE("object types: PATCH keeps what the body does not name, PUT replaces all",
          "[http][catalog]") {
  TestServer s;
  // An imported box and lines of sight, as `asr-server seed` leaves them.
  REQUIRE(s.request("POST", "/v1/imports", slurp(asr_ros_data("worlds/bounding_box_corners.xml")),
                    "application/xml")
              .status == 201);
  const json before = s.get("/v1/object-types/Cup").json();
  REQUIRE(before["bounding_box_default"] == false);

  auto patched = s.request("PATCH", "/v1/object-types/Cup", R"({"detection_seconds": 1.5})",
                           "application/merge-patch+json");
  REQUIRE(patched.status == 200);
  json expected = before;
  expected["detection_seconds"] = 1.5;
  CHECK(patched.json() == expected);  // only the named field changed
  CHECK(s.get("/v1/object-types/Cup").json() == expected);
  // null resets one field to its default; application/json is accepted too.
  auto reset =
      s.request("PATCH", "/v1/object-types/Cup", R"({"bounding_box": null})", "application/json");
  REQUIRE(reset.status == 200);
  CHECK(reset.json()["bounding_box_default"] == true);
  CHECK(reset.json()["detection_seconds"] == 1.5);
  // A bad patch changes nothing and names the field.
  auto bad = s.request("PATCH", "/v1/object-types/Cup", R"({"detection_seconds": -1, "mesh": "x"})",
                       "application/merge-patch+json");
  CHECK(bad.status == 422);
  CHECK(bad.json()["pointer"] == "/detection_seconds");
  CHECK(s.get("/v1/object-types/Cup").json() == reset.json());
  CHECK(s.request("PATCH", "/v1/object-types/Nope", "{}", "application/merge-patch+json").status ==
        404);
  // PUT is a full replacement: the imported box is gone with a body that does not name it.
  REQUIRE(s.request("POST", "/v1/imports", slurp(asr_ros_data("worlds/bounding_box_corners.xml")),
                    "application/xml")
              .status == 201);
  auto put = s.put_json("/v1/object-types/Cup", R"({"detection_seconds": 2.0})");
  REQUIRE(put.status == 200);
  CHECK(put.json()["bounding_box_default"] == true);
  CHECK(put.json()["detection_seconds"] == 2.0);
}

TEST_CASE("environments: put, get with and without cells, replace, delete", "[http][catalog]") {
  TestServer s;
  const json env = {{"occupancy_grid",
                     {{"resolution", 0.5},
                      {"origin", {-1.0, -1.0}},
                      {"width", 2},
                      {"height", 2},
                      {"cells", {0, 100, -1, 0}}}},
                    {"furniture",
                     {{{"name", "table"},
                       {"pose", {{"position", {0, 0, 0.37}}, {"orientation", {1, 0, 0, 0}}}},
                       {"half_extents", {0.6, 0.4, 0.37}}}}},
                    {"objects", {observation("Cup", "7", 0.2)}}};
  auto put = s.put_json("/v1/environments/lab", env.dump());
  REQUIRE(put.status == 201);
  CHECK(put.json()["object_count"] == 1);
  CHECK(put.json()["occupancy_grid"]["width"] == 2);
  auto got = s.get("/v1/environments/lab").json();
  CHECK(got["occupancy_grid"]["cells"] == json({0, 100, -1, 0}));
  CHECK(got["objects"][0]["id"] == "7");
  CHECK(got["furniture"][0]["half_extents"][2] == 0.37);
  auto no_cells = s.get("/v1/environments/lab?cells=false").json();
  CHECK_FALSE(no_cells["occupancy_grid"].contains("cells"));
  CHECK(s.get("/v1/environments/lab?cells=maybe").status == 422);
  auto again = s.put_json("/v1/environments/lab", R"({"objects": []})");
  CHECK(again.status == 200);
  CHECK(again.json()["occupancy_grid"].is_null());
  CHECK(s.get("/v1/environments").json()["environments"].size() == 1);
  CHECK(s.del("/v1/environments/lab").status == 204);
  CHECK(s.get("/v1/environments/lab").status == 404);
}
