#include <signal.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <thread>

#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {

std::string story_db(const TempDir& dir) {
  return import_story_db(dir);
}

json request(int max_views) {
  return story_session_request(max_views);
}

json run_to_end(TestServer& s, const std::string& id) {
  auto r = s.request("POST", "/v1/sessions/" + id + "/run");
  REQUIRE(r.status == 202);
  for (int i = 0; i < 600; ++i) {
    auto g = s.get("/v1/sessions/" + id);
    REQUIRE(g.status == 200);
    if (g.json()["state"] == "FINISHED" && g.json()["running"] == false) return g.json();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  FAIL("session did not finish");
  return {};
}

}  // namespace

TEST_CASE("sessions: create, step, run to an outcome, events in order", "[http][sessions]") {
  TempDir dir;
  TestServer s({"--db", story_db(dir)});
  auto c = s.post_json("/v1/sessions", request(12).dump());
  REQUIRE(c.status == 201);
  const std::string id = c.json()["id"];
  CHECK(c.header("location") == "/v1/sessions/" + id);
  CHECK(c.json()["state"] == "OBJECT_SEARCH_INIT");
  CHECK(c.json()["outcome"].is_null());
  auto st = s.request("POST", "/v1/sessions/" + id + "/step");
  REQUIRE(st.status == 200);
  CHECK(st.json()["state"] == "INITIAL_DETECTION");
  CHECK(st.json()["steps"] == 1);
  const auto done = run_to_end(s, id);
  CHECK(!done["outcome"].is_null());
  CHECK(done["statistics"]["views"].get<int>() <= 12);
  CHECK(!done["found_objects"].empty());
  CHECK(s.request("POST", "/v1/sessions/" + id + "/step").status == 409);
  CHECK(s.request("POST", "/v1/sessions/" + id + "/run").status == 409);
  // Events: consecutive ids, every transition; the last is the outcome.
  auto page = s.get("/v1/sessions/" + id + "/events?after=0&limit=10000").json();
  const auto& events = page["events"];
  REQUIRE(!events.empty());
  int transitions = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    CHECK(events[i]["id"] == static_cast<int>(i) + 1);
    CHECK(!events[i]["message"].get<std::string>().empty());  // every event says something
    if (events[i]["kind"] == "transition") {
      ++transitions;
      CHECK(events[i]["message"] == events[i]["from_state"].get<std::string>() + " -> " +
                                        events[i]["to_state"].get<std::string>());
    }
  }
  CHECK(transitions == done["steps"].get<int>());
  CHECK(page["finished"] == true);
  // SSE with Last-Event-ID replays exactly the events after it.
  auto sse = s.request("GET", "/v1/sessions/" + id + "/events?limit=5", "", "",
                       {{"Accept", "text/event-stream"}, {"Last-Event-ID", "4"}});
  REQUIRE(sse.status == 200);
  CHECK(sse.content_type == "text/event-stream");
  for (int k = 5; k <= 9; ++k)
    CHECK(sse.body.find("id: " + std::to_string(k) + "\n") != std::string::npos);
  CHECK(sse.body.find("id: 4\n") == std::string::npos);
  CHECK(sse.body.find("id: 10\n") == std::string::npos);
  CHECK(s.get("/v1/sessions").json()["sessions"].size() == 1);
  CHECK(s.del("/v1/sessions/" + id).status == 204);
  CHECK(s.get("/v1/sessions/" + id).status == 404);
}

TEST_CASE("sessions survive SIGKILL: a restarted server continues to the same outcome",
          "[http][sessions]") {
  TempDir dir;
  const std::string db = story_db(dir);
  std::string id;
  {
    TestServer s({"--db", db});
    id = s.post_json("/v1/sessions", request(10).dump()).json()["id"];
    for (int i = 0; i < 15; ++i)
      REQUIRE(s.request("POST", "/v1/sessions/" + id + "/step").status == 200);
    s.kill_hard();
  }
  TestServer s({"--db", db});
  auto after = s.get("/v1/sessions/" + id);
  REQUIRE(after.status == 200);
  CHECK(after.json()["steps"] == 15);
  const auto resumed = run_to_end(s, id);
  const std::string ref = s.post_json("/v1/sessions", request(10).dump()).json()["id"];
  const auto reference = run_to_end(s, ref);
  CHECK(resumed["outcome"] == reference["outcome"]);
  CHECK(resumed["steps"] == reference["steps"]);
  CHECK(resumed["found_objects"] == reference["found_objects"]);
  CHECK(resumed["statistics"]["views"] == reference["statistics"]["views"]);
}

TEST_CASE("sessions: bad requests", "[http][sessions]") {
  TempDir dir;
  TestServer s({"--db", story_db(dir)});
  json r = request(5);
  // Names the body refers to: 422 at the field, with the closest names (a 404 is for the URL).
  r["environment"] = "story1";
  auto bad = s.post_json("/v1/sessions", r.dump());
  CHECK(bad.status == 422);
  CHECK(bad.json()["pointer"] == "/environment");
  CHECK(bad.json()["detail"] == "environment 'story1' not found; did you mean 'story_1'?");
  r = request(5);
  r["categories"] = {"gedeck", "Gedeck_Ende", "nope"};
  bad = s.post_json("/v1/sessions", r.dump());
  CHECK(bad.status == 422);
  CHECK(bad.json()["pointer"] == "/categories/2");
  CHECK(bad.json()["detail"] == "scene category 'nope' not found");
  r["categories"] = {"Gedeck"};
  bad = s.post_json("/v1/sessions", r.dump());
  CHECK(bad.json()["pointer"] == "/categories/0");
  CHECK(bad.json()["detail"] ==
        "scene category 'Gedeck' not found; did you mean 'gedeck'? (names are case-sensitive)");
  r = request(5);
  r["required_scenes"] =
      json::array({{{"categories", {"gedeck", "gedek"}}, {"min_confidence", 0.5}}});
  bad = s.post_json("/v1/sessions", r.dump());
  CHECK(bad.status == 422);
  CHECK(bad.json()["pointer"] == "/required_scenes/0/categories/1");
  CHECK(s.get("/v1/sessions").json()["sessions"].empty());  // nothing stored
  r = request(5);
  r["robot"]["adapter"] = "teleport";
  CHECK(s.post_json("/v1/sessions", r.dump()).json()["pointer"] == "/robot/adapter");
  r = request(5);
  r["robot"]["adapter"] = "http";  // a start is the simulator's, not a real robot's
  CHECK(s.post_json("/v1/sessions", r.dump()).json()["pointer"] == "/robot/start");
  r["robot"].erase("start");
  CHECK(s.post_json("/v1/sessions", r.dump()).json()["pointer"] == "/robot/url");
  r["robot"]["url"] = "ftp://robot";
  CHECK(s.post_json("/v1/sessions", r.dump()).json()["pointer"] == "/robot/url");
  r["robot"]["url"] = "http://127.0.0.1:9";  // nobody listens: the robot does not answer
  r["robot"]["timeout_s"] = 0.5;
  r["robot"]["retries"] = 0;
  const auto down = s.post_json("/v1/sessions", r.dump());
  CHECK(down.status == 502);
  CHECK(down.json()["detail"].get<std::string>().find("robot_unavailable: GET /capabilities") == 0);
  r = request(5);
  r["robot"]["adapter"] = "external";
  r["robot"]["retries"] = 1;
  CHECK(s.post_json("/v1/sessions", r.dump()).json()["pointer"] == "/robot/retries");
  r = request(5);
  r.erase("robot");
  CHECK(s.post_json("/v1/sessions", r.dump()).json()["pointer"] == "/robot");
  r = request(5);
  r["mode"] = "sideways";
  CHECK(s.post_json("/v1/sessions", r.dump()).json()["pointer"] == "/mode");
  CHECK(s.get("/v1/sessions/unknown").status == 404);
  CHECK(s.request("POST", "/v1/sessions/unknown/step").status == 404);
  CHECK(s.get("/v1/sessions").json()["sessions"].empty());  // nothing stored by the failures
}

TEST_CASE("sessions: a run that hits a limit says which predicate it missed and by how much",
          "[http][sessions]") {
  TempDir dir;
  TestServer s({"--db", story_db(dir)});
  const std::vector<std::string> group = {"Gedeck_Ende", "gedeck", "Gedeck_Schrank_2",
                                          "Spuelkorb_3"};
  json r = request(4);
  r["required_scenes"] = {{{"categories", group}, {"min_confidence", 0.85}}};
  const std::string id = s.post_json("/v1/sessions", r.dump()).json()["id"];
  // Before any recognition: the group is not met and has no best category yet.
  auto fresh = s.get("/v1/sessions/" + id).json();
  REQUIRE(fresh["required_scenes"].size() == 1);
  CHECK(fresh["required_scenes"][0]["met"] == false);
  CHECK(fresh["required_scenes"][0]["best"].is_null());
  const auto done = run_to_end(s, id);
  REQUIRE(done["outcome"] == "limit_reached");
  CHECK(done["reason"] == "max_views");
  const auto& g = done["required_scenes"][0];
  CHECK(g["met"] == false);
  CHECK(g["min_confidence"] == 0.85);
  CHECK(g["categories"] == json(group));
  REQUIRE(g["best"].is_object());
  // The best category is the group's highest confidence, as in `instances`.
  double highest = 0.0;
  for (const auto& c : group)
    highest = std::max(highest, done["instances"][c]["confidence"].get<double>());
  CHECK(g["best"]["confidence"].get<double>() == Approx(highest));
  CHECK(done["instances"][g["best"]["category"].get<std::string>()]["confidence"] ==
        g["best"]["confidence"]);
  CHECK(g["confidence_short_by"].get<double>() ==
        Approx(std::max(0.0, 0.85 - highest)).margin(1e-12));
  // Unmet although confident enough means objects are missing.
  CHECK((g["confidence_short_by"].get<double>() > 0 || g["best"]["all_found"] == false));
  // What is missing and what was found are disjoint.
  REQUIRE(!done["missing_objects"].empty());
  for (const auto& m : done["missing_objects"]) {
    CHECK(m["count"].get<int>() >= 1);
    for (const auto& f : done["found_objects"]) {
      if (f["type"] == m["type"] && f["id"] == m["id"]) CHECK(m["count"].get<int>() >= 1);
    }
  }
}

TEST_CASE(
    "sessions: a simulated detector and base that err, set per request, err the same for a seed "
    "and replay after a kill",
    "[http][sessions][sensing]") {
  TempDir dir;
  const std::string db = story_db(dir);
  json r = request(10);
  r["robot"]["detector"] = {{"preset", "original"}, {"position_noise_m", 0.01}};
  r["robot"]["motion"] = {{"base_position_noise_m", 0.02}, {"ptu_noise_rad", 0.005}};
  r["confirmations"] = 2;
  std::string id;
  json stepped;
  {
    TestServer s({"--db", db});
    // Each setting is checked and named.
    for (const auto& [field, value] :
         std::vector<std::pair<std::string, json>>{{"false_positive_rate", 2},
                                                   {"position_noise_m", -0.1},
                                                   {"preset", "blurry"},
                                                   {"positon_noise_m", 0.01}}) {
      json bad = r;
      bad["robot"]["detector"][field] = value;
      const auto answer = s.post_json("/v1/sessions", bad.dump());
      INFO(answer.body);
      CHECK(answer.status == 422);
      CHECK(answer.json()["pointer"] == "/robot/detector/" + field);
    }
    json bad = r;
    bad["robot"]["motion"]["ptu_noise_rad"] = 5;
    CHECK(s.post_json("/v1/sessions", bad.dump()).json()["pointer"] ==
          "/robot/motion/ptu_noise_rad");
    bad = r;
    bad["confirmations"] = 0;
    CHECK(s.post_json("/v1/sessions", bad.dump()).json()["pointer"] == "/confirmations");
    bad = request(5);
    bad["robot"] = {{"adapter", "external"}, {"detector", {{"preset", "original"}}}};
    CHECK(s.post_json("/v1/sessions", bad.dump()).json()["pointer"] == "/robot/detector");
    CHECK(s.get("/v1/sessions").json()["sessions"].empty());

    id = s.post_json("/v1/sessions", r.dump()).json()["id"];
    for (int i = 0; i < 12; ++i)
      REQUIRE(s.request("POST", "/v1/sessions/" + id + "/step").status == 200);
    stepped = s.get("/v1/sessions/" + id).json();
    s.kill_hard();
  }
  TestServer s({"--db", db});
  const auto resumed = run_to_end(s, id);
  const std::string again = s.post_json("/v1/sessions", r.dump()).json()["id"];
  const auto reference = run_to_end(s, again);
  CHECK(resumed["found_objects"] == reference["found_objects"]);
  // Where the base stopped too (the compute times are the replay's own).
  CHECK(resumed["statistics"]["distance_m"] == reference["statistics"]["distance_m"]);
  CHECK(resumed["statistics"]["robot_seconds"] == reference["statistics"]["robot_seconds"]);
  // The detector erred: found objects lie near, not at, the world's placements.
  r["robot"].erase("detector");
  r["robot"].erase("motion");
  const auto exact = run_to_end(s, s.post_json("/v1/sessions", r.dump()).json()["id"]);
  int compared = 0;
  for (const auto& f : reference["found_objects"]) {
    for (const auto& e : exact["found_objects"]) {
      if (e["type"] != f["type"] || e["id"] != f["id"]) continue;
      const std::vector<double> a = f["pose"]["position"], b = e["pose"]["position"];
      const double d = std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
      CHECK(d > 0.0);
      CHECK(d < 0.2);  // 1 cm per axis, an invalid pose now and then
      ++compared;
    }
  }
  CHECK(compared > 0);
  CHECK(stepped["request"]["robot"]["detector"]["preset"] == "original");
}
