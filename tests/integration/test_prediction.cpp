#include <catch2/catch.hpp>
#include <cmath>

#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {

json first_snapshot(TestServer& s, const std::string& category) {
  const auto demos =
      s.get("/v1/scene-categories/" + category + "/demonstrations").json()["demonstrations"];
  const auto full = s.get("/v1/scene-categories/" + category + "/demonstrations/" +
                          std::to_string(demos[0]["id"].get<long long>()))
                        .json();
  json objects = json::array();
  for (const auto& o : full["snapshots"][0]["objects"])
    objects.push_back({{"type", o["type"]}, {"id", o["id"]}, {"pose", o["pose"]}});
  return objects;
}

double distance(const json& a, const json& b) {
  double d = 0;
  for (int i = 0; i < 3; ++i) d += std::pow(a[i].get<double>() - b[i].get<double>(), 2);
  return std::sqrt(d);
}

}  // namespace

TEST_CASE("predict from objects: the missing object is predicted where it was",
          "[http][prediction]") {
  TestServer s;
  REQUIRE(s.request("POST", "/v1/imports", slurp(asr_ros_data("recordings/breakfast_merge.sqlite")),
                    "application/vnd.sqlite3")
              .status == 201);
  json objects = first_snapshot(s, "scene_a");
  const json missing = objects[1];
  objects.erase(1);
  auto r = s.post_json("/v1/predict",
                       json{{"objects", objects}, {"categories", {"scene_a"}}, {"seed", 3}}.dump());
  REQUIRE(r.status == 200);
  const auto j = r.json();
  REQUIRE(!j["predictions"].empty());
  double best = 1e9;
  for (const auto& p : j["predictions"]) {
    CHECK(p["type"] == missing["type"]);
    CHECK(p["lines_of_sight"].size() == 9);  // default lines: no metadata stored
    best = std::min(best, distance(p["pose"]["position"], missing["pose"]["position"]));
  }
  CHECK(best < 0.02);
  int draws = 0;
  for (const auto& si : j["sampled_instances"]) draws += si["draws"].get<int>();
  CHECK(draws == 20);
  // Same seed, same predictions.
  auto again = s.post_json(
      "/v1/predict", json{{"objects", objects}, {"categories", {"scene_a"}}, {"seed", 3}}.dump());
  CHECK(again.json()["predictions"] == j["predictions"]);
}

TEST_CASE("predict from instances, complete instances predict nothing, errors",
          "[http][prediction]") {
  TestServer s;
  REQUIRE(s.request("POST", "/v1/imports", slurp(asr_ros_data("recordings/breakfast_merge.sqlite")),
                    "application/vnd.sqlite3")
              .status == 201);
  json objects = first_snapshot(s, "scene_b");
  auto full = s.post_json("/v1/recognize", json{{"objects", objects},
                                                {"categories", {"scene_b"}},
                                                {"max_results_per_category", 1}}
                                               .dump())
                  .json();
  REQUIRE(full["instances"][0]["complete"] == true);
  auto none = s.post_json("/v1/predict", json{{"instances", full["instances"]}}.dump());
  REQUIRE(none.status == 200);
  CHECK(none.json()["predictions"].empty());

  objects.erase(0);
  auto partial =
      s.post_json("/v1/recognize", json{{"objects", objects}, {"categories", {"scene_b"}}}.dump())
          .json();
  auto p = s.post_json(
      "/v1/predict",
      json{{"instances", partial["instances"]}, {"sample_size", 5}, {"predictions_per_object", 3}}
          .dump());
  REQUIRE(p.status == 200);
  CHECK(p.json()["predictions"].size() == 15);  // 5 draws × 3 × one missing object
  CHECK(p.json()["sampled_instances"].size() + p.json()["remaining_instances"].size() ==
        partial["instances"].size());

  json unknown = partial["instances"];
  unknown[0]["category"] = "nope";
  const auto unknown_category = s.post_json("/v1/predict", json{{"instances", unknown}}.dump());
  CHECK(unknown_category.status == 422);
  CHECK(unknown_category.json()["pointer"] == "/instances/0/category");
  CHECK(s.post_json("/v1/predict",
                    json{{"instances", partial["instances"]}, {"sample_size", 0}}.dump())
            .json()["pointer"] == "/sample_size");
  CHECK(s.post_json("/v1/predict",
                    json{{"instances", partial["instances"]}, {"sample_size", -3}}.dump())
            .status == 422);
  CHECK(s.post_json("/v1/predict", R"({})").status == 422);
  CHECK(s.post_json("/v1/predict",
                    json{{"objects", json::array()}, {"instances", json::array()}}.dump())
            .status == 422);
  auto empty = s.post_json("/v1/predict", R"({"objects": []})");
  REQUIRE(empty.status == 200);
  CHECK(empty.json()["predictions"].empty());
}
