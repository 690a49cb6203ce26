#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <Eigen/Core>

#include "tests/support/command.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

TEST_CASE("POST /v1/imports of story_1.sqlite reports and stores the documented counts",
          "[http][import]") {
  TestServer s;
  auto r = s.request("POST", "/v1/imports", slurp(asr_ros_data("recordings/story_1.sqlite")),
                     "application/vnd.sqlite3");
  REQUIRE(r.status == 201);
  const auto j = r.json();
  CHECK(j["kind"] == "asr_ros_database");
  CHECK(j["counts"]["categories"] == 4);
  CHECK(j["counts"]["snapshots"] == 552);
  CHECK(j["counts"]["observations"] == 4753);
  CHECK(j["counts"]["isms"] == 17);
  CHECK(j["counts"]["votes"] == 9884);
  const auto cats = s.get("/v1/scene-categories").json()["scene_categories"];
  REQUIRE(cats.size() == 4);
  int snapshots = 0, observations = 0;
  for (const auto& c : cats) {
    snapshots += c["snapshot_count"].get<int>();
    observations += c["observation_count"].get<int>();
    CHECK(c["model_source"] == "imported");
  }
  CHECK(snapshots == 552);
  CHECK(observations == 4753);
  CHECK(s.get("/v1/scene-categories/Gedeck_Ende").json()["snapshot_count"] == 220);

  // The same file again: nothing new, reported as already present.
  auto again = s.request("POST", "/v1/imports", slurp(asr_ros_data("recordings/story_1.sqlite")),
                         "application/vnd.sqlite3");
  CHECK(again.status == 200);
  CHECK(again.json()["skipped"].size() == 4);
  CHECK(again.json()["counts"]["observations"] == 0);
  auto replaced =
      s.request("POST", "/v1/imports?replace=true",
                slurp(asr_ros_data("recordings/story_1.sqlite")), "application/vnd.sqlite3");
  CHECK(replaced.status == 201);
  CHECK(replaced.json()["counts"]["votes"] == 9884);
  CHECK(s.get("/v1/scene-categories").json()["scene_categories"].size() == 4);
}

TEST_CASE("breakfast_merge.sqlite over HTTP", "[http][import]") {
  TestServer s;
  auto r =
      s.request("POST", "/v1/imports", slurp(asr_ros_data("recordings/breakfast_merge.sqlite")),
                "application/octet-stream");
  REQUIRE(r.status == 201);
  CHECK(r.json()["counts"]["categories"] == 2);
  CHECK(r.json()["counts"]["snapshots"] == 40);
  CHECK(r.json()["counts"]["observations"] == 180);
  CHECK(r.json()["counts"]["votes"] == 180);
}

TEST_CASE("world, bounding-box and lines-of-sight imports over HTTP", "[http][import]") {
  TestServer s;
  const std::string world = slurp(asr_ros_data("worlds/scene_a_correct.xml"));
  auto missing = s.request("POST", "/v1/imports", world, "application/xml");
  CHECK(missing.status == 422);
  CHECK(missing.json()["pointer"] == "environment");
  auto w = s.request("POST", "/v1/imports?environment=breakfast", world, "application/xml");
  REQUIRE(w.status == 201);
  CHECK(w.json()["environments"] == json({"breakfast"}));
  auto env = s.get("/v1/environments/breakfast").json();
  CHECK(env["objects"].size() == 4);
  CHECK(env["objects"][0]["type"] == "Cup");

  auto b = s.request("POST", "/v1/imports", slurp(asr_ros_data("worlds/bounding_box_corners.xml")),
                     "application/xml");
  REQUIRE(b.status == 201);
  CHECK(b.json()["kind"] == "bounding_boxes");
  CHECK(s.get("/v1/object-types/PlateDeep").json()["bounding_box_default"] == false);

  auto n =
      s.request("POST", "/v1/imports?type=Smacks",
                slurp(asr_ros_objects("textured_objects/Smacks/normals.nv.txt")), "text/plain");
  REQUIRE(n.status == 201);
  auto smacks = s.get("/v1/object-types/Smacks").json();
  CHECK(smacks["lines_of_sight_default"] == false);
  CHECK(smacks["lines_of_sight"].size() == 9);
  CHECK(s.request("POST", "/v1/imports", "0,0,1", "text/plain").status == 422);  // no type
}

TEST_CASE("imports with an offset move recordings and worlds, not the models", "[http][import]") {
  TestServer plain;
  TestServer moved;
  const std::string db = slurp(asr_ros_data("recordings/breakfast_merge.sqlite"));
  const std::string world = slurp(asr_ros_data("worlds/scene_a_correct.xml"));
  REQUIRE(plain.request("POST", "/v1/imports", db, "application/vnd.sqlite3").status == 201);
  REQUIRE(plain.request("POST", "/v1/imports?environment=w", world, "application/xml").status ==
          201);
  REQUIRE(moved.request("POST", "/v1/imports?offset=0.5,-1,1.41", db, "application/vnd.sqlite3")
              .status == 201);
  REQUIRE(
      moved
          .request("POST", "/v1/imports?environment=w&offset=0.5,-1,1.41", world, "application/xml")
          .status == 201);
  const Eigen::Vector3d offset(0.5, -1, 1.41);
  auto position = [](const json& pose) {
    return Eigen::Vector3d(pose["position"][0], pose["position"][1], pose["position"][2]);
  };
  const auto a = plain.get("/v1/environments/w?cells=false").json()["objects"];
  const auto b = moved.get("/v1/environments/w?cells=false").json()["objects"];
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK((position(b[i]["pose"]) - position(a[i]["pose"]) - offset).norm() < 1e-9);
    CHECK(b[i]["pose"]["orientation"] == a[i]["pose"]["orientation"]);
  }
  const std::string demos = "/v1/scene-categories/scene_a/demonstrations";
  const auto da =
      plain
          .get(demos + "/" +
               std::to_string(plain.get(demos).json()["demonstrations"][0]["id"].get<int>()))
          .json();
  const auto dbm =
      moved
          .get(demos + "/" +
               std::to_string(moved.get(demos).json()["demonstrations"][0]["id"].get<int>()))
          .json();
  const auto& oa = da["snapshots"][3]["objects"][1];
  const auto& ob = dbm["snapshots"][3]["objects"][1];
  CHECK((position(ob["pose"]) - position(oa["pose"]) - offset).norm() < 1e-9);
  // The model's votes are relative: both trees are the same.
  CHECK(plain.get("/v1/scene-categories/scene_a/model").json()["isms"] ==
        moved.get("/v1/scene-categories/scene_a/model").json()["isms"]);
  for (const char* bad : {"1,2", "1,2,x", "0,0,1e9", "1,2,3,4"}) {
    INFO(bad);
    auto r = moved.request("POST", std::string("/v1/imports?environment=v&offset=") + bad, world,
                           "application/xml");
    CHECK(r.status == 422);
    CHECK(r.json()["pointer"] == "offset");
  }
}

TEST_CASE("a corrupt or foreign import is a 422 and stores nothing", "[http][import]") {
  TestServer s;
  const std::string story = slurp(asr_ros_data("recordings/story_1.sqlite"));
  for (const std::string& body :
       {std::string("SQLite format 3") + std::string(1, '\0') + "junk junk", story.substr(0, 60000),
        std::string("hello, not a file")}) {
    auto r = s.request("POST", "/v1/imports", body, "application/vnd.sqlite3");
    CHECK(r.status == 422);
    CHECK(r.content_type == "application/problem+json");
  }
  auto xml =
      s.request("POST", "/v1/imports?environment=x",
                "<Objects><Object type=\"Cup\" id=\"1\">1,2</Object></Objects>", "application/xml");
  CHECK(xml.status == 422);
  CHECK(s.request("POST", "/v1/imports", "{}", "application/json").status == 415);
  CHECK(s.get("/v1/scene-categories").json()["scene_categories"].empty());
  CHECK(s.get("/v1/environments").json()["environments"].empty());
}

TEST_CASE("asr-server import: files by kind, one transaction each", "[cli][import]") {
  TempDir dir;
  const std::string db = dir.file("cli.sqlite");
  const std::string bin = ASR_SERVER_BIN;
  const std::string cmd =
      bin + " import --db " + db + " " + asr_ros_data("recordings/breakfast_merge.sqlite") + " " +
      asr_ros_data("worlds/scene_a_correct.xml") + " " +
      asr_ros_data("worlds/bounding_box_corners.xml") + " " +
      asr_ros_data("environment/map_labor_manual_rearranged_anteroom.yaml") + " 2>&1";
  auto [code, out] = run_command(cmd);
  CHECK(code == 0);
  CHECK(out.find("2 categories, 40 snapshots, 180 observations") != std::string::npos);
  auto [code2, out2] = run_command(bin + " import --db " + db + " " +
                                   asr_ros_data("recordings/breakfast_merge.sqlite") + " 2>&1");
  CHECK(code2 == 0);
  CHECK(out2.find("already present (skipped): scene_a scene_b") != std::string::npos);
  auto [code3, out3] = run_command(bin + " import --db " + db + " /etc/hostname 2>&1");
  CHECK(code3 == 1);
  CHECK(out3.find("nothing stored") != std::string::npos);
  TestServer s({"--db", db});
  CHECK(s.get("/v1/scene-categories").json()["scene_categories"].size() == 2);
  auto env = s.get("/v1/environments/scene_a_correct?cells=false").json();
  CHECK(env["objects"].size() == 4);
  auto lab = s.get("/v1/environments/map_labor_manual_rearranged_anteroom?cells=false").json();
  CHECK(lab["occupancy_grid"]["width"] == 500);
  CHECK(s.get("/v1/object-types/Cup").json()["bounding_box_default"] == false);
}
