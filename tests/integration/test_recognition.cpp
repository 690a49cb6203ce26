#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {

// The snapshots of a category as observation lists (from the demonstration resource).
std::vector<json> snapshots_of(TestServer& s, const std::string& category) {
  const auto demos =
      s.get("/v1/scene-categories/" + category + "/demonstrations").json()["demonstrations"];
  REQUIRE(!demos.empty());
  const auto full = s.get("/v1/scene-categories/" + category + "/demonstrations/" +
                          std::to_string(demos[0]["id"].get<long long>()))
                        .json();
  std::vector<json> out;
  for (const auto& snap : full["snapshots"]) {
    json objects = json::array();
    for (const auto& o : snap["objects"])
      objects.push_back({{"type", o["type"]}, {"id", o["id"]}, {"pose", o["pose"]}});
    out.push_back(objects);
  }
  return out;
}

double best_for(const json& response, const std::string& category) {
  for (const auto& i : response["instances"]) {
    if (i["category"] == category)
      return i["confidence"].get<double>();  // sorted: the first is the best
  }
  return 0.0;
}

void import_breakfast(TestServer& s) {
  REQUIRE(s.request("POST", "/v1/imports", slurp(asr_ros_data("recordings/breakfast_merge.sqlite")),
                    "application/vnd.sqlite3")
              .status == 201);
}

}  // namespace

TEST_CASE("learn a model over HTTP and recognize the training snapshots", "[http][recognition]") {
  TestServer s;
  import_breakfast(s);
  auto learned =
      s.post_json("/v1/scene-categories/scene_a/model", R"({"max_angle_deviation_deg": 45})");
  REQUIRE(learned.status == 201);
  const auto m = learned.json();
  CHECK(m["source"] == "learned");
  CHECK(m["root"] == "scene_a");
  CHECK(m["objects"].size() == 4);
  CHECK(m["parameters"]["max_angle_deviation_deg"] == 45.0);
  CHECK(learned.header("location") == "/v1/scene-categories/scene_a/model");
  int leaves = 0;
  for (const auto& o : m["objects"]) leaves += o["occurrences"].get<int>();
  for (const auto& i : m["isms"]) {
    if (i["name"] == "scene_a") CHECK(i["expected_max_weight"] == leaves);
  }
  CHECK(s.get("/v1/scene-categories/scene_a/model").json()["vote_count"] == m["vote_count"]);
  CHECK(s.get("/v1/scene-categories/scene_a").json()["model_source"] == "learned");

  const auto snaps = snapshots_of(s, "scene_a");
  for (std::size_t t = 0; t < snaps.size(); t += 5) {
    auto r = s.post_json("/v1/recognize",
                         json{{"objects", snaps[t]}, {"categories", {"scene_a"}}}.dump());
    REQUIRE(r.status == 200);
    const auto j = r.json();
    CHECK(best_for(j, "scene_a") == Approx(1.0).margin(1e-6));
    CHECK(j["instances"][0]["complete"] == true);
    CHECK(j["instances"][0]["objects"].size() == 4);
    CHECK(j["categories_evaluated"] == json({"scene_a"}));
  }
}

TEST_CASE("recognize against the imported models: own category first, sorted",
          "[http][recognition]") {
  TestServer s;
  import_breakfast(s);
  const auto snaps = snapshots_of(s, "scene_b");
  auto r = s.post_json("/v1/recognize", json{{"objects", snaps[0]}, {"rater", "simple"}}.dump());
  REQUIRE(r.status == 200);
  const auto j = r.json();
  REQUIRE(!j["instances"].empty());
  CHECK(j["instances"][0]["category"] == "scene_b");
  CHECK(j["instances"][0]["confidence"].get<double>() == Approx(1.0).margin(1e-6));
  double previous = 2.0;
  for (const auto& i : j["instances"]) {
    CHECK(i["confidence"].get<double>() <= previous);
    previous = i["confidence"].get<double>();
  }
  // Dropping one object: it is reported missing and the instance is partial.
  json partial = snaps[0];
  const auto dropped = partial.back();
  partial.erase(partial.size() - 1);
  auto p = s.post_json("/v1/recognize", json{{"objects", partial},
                                             {"rater", "simple"},
                                             {"categories", {"scene_b"}},
                                             {"max_results_per_category", 1}}
                                            .dump());
  REQUIRE(p.status == 200);
  const auto top = p.json()["instances"][0];
  CHECK(p.json()["instances"].size() == 1);
  CHECK(top["complete"] == false);
  REQUIRE(top["missing"].size() == 1);
  CHECK(top["missing"][0]["type"] == dropped["type"]);
  CHECK(top["confidence"].get<double>() < 1.0);
}

TEST_CASE("recognize: empty input, unknown category, missing model, bad parameters",
          "[http][recognition]") {
  TestServer s;
  import_breakfast(s);
  auto empty = s.post_json("/v1/recognize", R"({"objects": []})");
  REQUIRE(empty.status == 200);
  CHECK(empty.json()["instances"].empty());
  const auto nope = s.post_json("/v1/recognize", R"({"objects": [], "categories": ["nope"]})");
  CHECK(nope.status == 422);
  CHECK(nope.json()["pointer"] == "/categories/0");
  // Names are case-sensitive; the problem names the one meant.
  const auto upper =
      s.post_json("/v1/recognize", R"({"objects": [], "categories": ["scene_a", "Scene_B"]})");
  CHECK(upper.status == 422);
  CHECK(upper.json()["pointer"] == "/categories/1");
  CHECK(upper.json()["detail"].get<std::string>().find("did you mean 'scene_b'?") !=
        std::string::npos);
  s.post_json("/v1/scene-categories", R"({"name":"empty"})");
  CHECK(s.post_json("/v1/recognize", R"({"objects": [], "categories": ["empty"]})").status == 409);
  auto bad = s.post_json("/v1/recognize", R"({"objects": [], "bin_size": 0})");
  CHECK(bad.status == 422);
  CHECK(bad.json()["pointer"] == "/bin_size");
  CHECK(s.post_json("/v1/recognize", R"({"objects": [], "bin_size": -0.1})").status == 422);
  CHECK(s.post_json("/v1/recognize", R"({"objects": [], "bin_size": NaN})").status == 400);
  CHECK(s.post_json("/v1/recognize", R"({"objects": [], "rater": "fancy"})").json()["pointer"] ==
        "/rater");
  CHECK(s.post_json("/v1/recognize", R"({"objects": [], "max_projection_angle_deg": 0})").status ==
        422);
  CHECK(s.post_json("/v1/recognize", R"({"objects": [], "min_confidence": 1.5})").status == 422);
  CHECK(s.post_json("/v1/recognize", R"({})").json()["pointer"] == "/objects");
  auto zero_q = s.post_json(
      "/v1/recognize",
      R"({"objects": [{"type":"Cup","pose":{"position":[0,0,0],"orientation":[0,0,0,0]}}]})");
  CHECK(zero_q.json()["pointer"] == "/objects/0/pose/orientation");
}

TEST_CASE("model endpoints: 409 without demonstrations, 404s, delete, bad parameters",
          "[http][recognition]") {
  TestServer s;
  s.post_json("/v1/scene-categories", R"({"name":"empty"})");
  auto none = s.request("POST", "/v1/scene-categories/empty/model");
  CHECK(none.status == 409);
  CHECK(none.json()["detail"].get<std::string>().find("no demonstrations") != std::string::npos);
  CHECK(s.get("/v1/scene-categories/empty/model").status == 404);
  CHECK(s.request("POST", "/v1/scene-categories/nope/model").status == 404);
  import_breakfast(s);
  CHECK(s.post_json("/v1/scene-categories/scene_a/model", R"({"together_ratio": 2})")
            .json()["pointer"] == "/together_ratio");
  CHECK(s.post_json("/v1/scene-categories/scene_a/model", R"({"skips": 1.5})").status == 422);
  CHECK(s.post_json("/v1/scene-categories/scene_a/model", R"({"colour": 1})").status == 422);
  // The imported model is still there after the failed requests.
  CHECK(s.get("/v1/scene-categories/scene_a/model").json()["source"] == "imported");
  CHECK(s.del("/v1/scene-categories/scene_a/model").status == 204);
  CHECK(s.get("/v1/scene-categories/scene_a/model").status == 404);
  CHECK(s.del("/v1/scene-categories/scene_a/model").status == 404);
  CHECK(s.get("/v1/scene-categories/scene_a").json()["snapshot_count"] ==
        20);  // demonstrations stay
  // Learning again after a delete: the cache must not serve the old model.
  REQUIRE(s.request("POST", "/v1/scene-categories/scene_a/model").status == 201);
  const auto snaps = snapshots_of(s, "scene_a");
  auto r =
      s.post_json("/v1/recognize", json{{"objects", snaps[0]}, {"categories", {"scene_a"}}}.dump());
  CHECK(best_for(r.json(), "scene_a") == Approx(1.0).margin(1e-6));
}

TEST_CASE("learning reports each object's orientation stability and honours rotation invariance",
          "[http][recognition]") {
  TestServer s;
  import_breakfast(s);
  // Cup and PlateDeep are rotation-invariant (as in the asr-ros object database).
  for (const char* t : {"Cup", "PlateDeep"}) {
    REQUIRE(s.put_json(std::string("/v1/object-types/") + t, R"({"rotation_invariant": true})")
                .status == 201);
  }
  auto learned = s.post_json("/v1/scene-categories/scene_a/model", "{}");
  REQUIRE(learned.status == 201);
  const auto m = learned.json();
  CHECK(m["parameters"]["reference_rule"] == "stable_orientation");
  CHECK(m["parameters"]["unfold_flips"] == false);
  REQUIRE(m["tracks"].size() == 4);
  for (const auto& t : m["tracks"]) {
    INFO(t.dump());
    const bool invariant = t["type"] == "Cup" || t["type"] == "PlateDeep";
    CHECK(t["rotation_invariant"] == invariant);
    CHECK(t["flips"] == 0);  // the breakfast recording has no flipping object
    CHECK(t["orientation_spread_deg"].get<double>() < 20.0);
  }
  // An ISM is referenced on a rotation-invariant object only if all its members are such
  // objects; the stored model has no report.
  auto invariant = [](const json& type) { return type == "Cup" || type == "PlateDeep"; };
  for (const auto& i : m["isms"]) {
    bool all_invariant = true;
    for (const auto& member : i["members"])
      all_invariant = all_invariant && invariant(member["type"]);
    INFO(i.dump());
    if (!all_invariant) CHECK_FALSE(invariant(i["reference"]["type"]));
  }
  CHECK_FALSE(s.get("/v1/scene-categories/scene_a/model").json().contains("tracks"));
  // A training snapshot with the cup turned about its axis is still recognized completely.
  auto snap = snapshots_of(s, "scene_a")[4];
  for (auto& o : snap) {
    if (o["type"] != "Cup") continue;
    const auto& q = o["pose"]["orientation"];
    const Eigen::Quaterniond turned =
        Eigen::Quaterniond(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                           q[3].get<double>()) *
        Eigen::Quaterniond(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitY()));
    o["pose"]["orientation"] = {turned.w(), turned.x(), turned.y(), turned.z()};
  }
  auto r =
      s.post_json("/v1/recognize",
                  json{{"objects", snap}, {"categories", {"scene_a"}}, {"rater", "simple"}}.dump());
  REQUIRE(r.status == 200);
  CHECK(best_for(r.json(), "scene_a") == Approx(1.0).margin(1e-6));
  // The original rule can still be asked for; a bad rule names the field.
  auto orig =
      s.post_json("/v1/scene-categories/scene_a/model", R"({"reference_rule": "original"})");
  REQUIRE(orig.status == 201);
  CHECK(orig.json()["parameters"]["reference_rule"] == "original");
  auto bad = s.post_json("/v1/scene-categories/scene_a/model", R"({"reference_rule": "best"})");
  CHECK(bad.status == 422);
  CHECK(bad.json()["pointer"] == "/reference_rule");
}
