// Learning as a job (POST …/model with "trainer": "combinatorial", /v1/jobs): the job's life
// (queued, running, its progress as events, succeeded), what the stored model says of how it was
// made, the same tree for the same seed, cancel, deadline, a restart in the middle, bad
// parameters, a full queue; and recognition, prediction and sessions on optimised trees.
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <thread>

#include "tests/support/stream_client.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {

// Parameters that keep a job to a second or two on the story_1 categories.
json quick(int seed = 5) {
  return {{"trainer", "combinatorial"},
          {"seed", seed},
          {"evaluation_snapshots", 8},
          {"test_sets", 20},
          {"held_out", 3},
          {"max_evaluations", 30}};
}

// Parameters that keep a job on Gedeck_Ende busy for minutes (to cancel, stop or queue behind).
json slow() {
  return {{"trainer", "combinatorial"},
          {"test_sets", 2000},
          {"evaluation_snapshots", 200},
          {"held_out", 100}};
}

std::string submit(TestServer& s, const std::string& category, const json& body) {
  const auto r = s.post_json("/v1/scene-categories/" + category + "/model", body.dump());
  INFO(r.body);
  REQUIRE(r.status == 202);
  const std::string id = r.json()["id"];
  CHECK(r.header("location") == "/v1/jobs/" + id);
  CHECK(r.json()["state"] == "queued");
  return id;
}

json wait_ended(TestServer& s, const std::string& id, int seconds = 180) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while (std::chrono::steady_clock::now() < end) {
    const auto j = s.get("/v1/jobs/" + id).json();
    if (j["state"] != "queued" && j["state"] != "running") return j;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  FAIL("job " << id << " did not end within " << seconds << " s");
  return {};
}

// Waits until the job is in its topology search (it has evaluated something).
void wait_searching(TestServer& s, const std::string& id) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < end) {
    const auto j = s.get("/v1/jobs/" + id).json();
    if (j["state"] == "running" && j["progress"]["phase"] == "bounds") return;
    if (j["state"] == "running" && j["progress"]["phase"] == "search") return;
    REQUIRE((j["state"] == "queued" || j["state"] == "running"));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  FAIL("job " << id << " did not start");
}

json model(TestServer& s, const std::string& category) {
  const auto r = s.get("/v1/scene-categories/" + category + "/model");
  REQUIRE(r.status == 200);
  return r.json();
}

}  // namespace

TEST_CASE("a combinatorial model is learnt as a job, and the model says how it was made",
          "[http][jobs]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  const json imported = model(s, "Spuelkorb_3");
  CHECK(imported["trainer"].is_null());
  CHECK(imported["relation_count"].get<int>() > 0);  // the original's topology, as a graph
  const std::string id = submit(s, "Spuelkorb_3", quick());
  const json job = wait_ended(s, id);
  INFO(job.dump());
  REQUIRE(job["state"] == "succeeded");
  CHECK(job["attempts"] == 1);
  CHECK(job["error"].is_null());
  CHECK(job["progress"]["phase"] == "ended");
  CHECK(job["progress"]["evaluated"].get<int>() >= 1);
  // The budget ends the search between steps: a step under way finishes its neighbours (at most
  // max_neighbours, 20).
  CHECK(job["progress"]["evaluated"].get<int>() < 30 + 20);
  const json m = model(s, "Spuelkorb_3");
  // The end shows the search's last progress, not the last one shown while it ran (a fast search
  // reports many times within the 200 ms between shown ones).
  CHECK(job["progress"]["evaluated"] == m["optimisation"]["topologies_evaluated"]);
  CHECK(job["progress"]["steps"] == m["optimisation"]["steps"]);
  CHECK(m["source"] == "learned");
  CHECK(m["trainer"] == "combinatorial");
  CHECK(m["parameters"]["seed"] == 5);
  CHECK(m["parameters"]["test_sets"] == 20);
  CHECK(m["optimisation"]["job"] == id);
  CHECK(m["optimisation"]["terms"]["cost"].is_number());
  CHECK(m["relations"] == m["optimisation"]["relations"]);  // the tree models its topology
  CHECK(m["relation_count"] == m["relations"].size());
  CHECK(job["result"]["relations"] == m["relations"]);
  // Same data, parameters and seed: the same topology and tree.
  const json again = wait_ended(s, submit(s, "Spuelkorb_3", quick()));
  REQUIRE(again["state"] == "succeeded");
  CHECK(again["result"]["relations"] == m["relations"]);
  CHECK(again["result"]["isms"] == m["isms"]);
  // The heuristic trainer stays synchronous, and says so.
  const auto h =
      s.post_json("/v1/scene-categories/Spuelkorb_3/model", R"({"trainer":"heuristic"})");
  REQUIRE(h.status == 201);
  CHECK(h.json()["trainer"] == "heuristic");
  CHECK(h.json()["optimisation"].is_null());
  // Jobs are listed newest first and can be forgotten once ended.
  const auto list = s.get("/v1/jobs").json()["jobs"];
  REQUIRE(list.size() == 2);
  CHECK(list[1]["id"] == id);
  CHECK(s.del("/v1/jobs/" + id).status == 204);
  CHECK(s.get("/v1/jobs/" + id).status == 404);
  CHECK(model(s, "Spuelkorb_3")["trainer"] == "heuristic");  // the model is not the job's
}

TEST_CASE("a job's progress streams as events, ending with its state", "[http][jobs][sse]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  const std::string id = submit(s, "Gedeck_Schrank_2", quick(2));
  StreamClient events(s.port(), "/v1/jobs/" + id + "/events", {{"Accept", "text/event-stream"}});
  REQUIRE(events.wait_closed(120000));
  CHECK(events.complete());
  const auto ev = parse_sse(events.body());
  REQUIRE(ev.size() >= 2);
  CHECK(ev.back().event == "end");
  CHECK(json::parse(ev.back().data)["state"] == "succeeded");
  int last_id = 0;
  std::string last_state;
  for (std::size_t i = 0; i + 1 < ev.size(); ++i) {
    CHECK(ev[i].event == "job");
    CHECK(ev[i].id > last_id);  // ids grow
    last_id = ev[i].id;
    const json j = json::parse(ev[i].data);
    CHECK(j["id"] == id);
    last_state = j["state"];
  }
  CHECK(last_state == "succeeded");  // the last `job` event is the ended job
  // An ended job's stream is its state and the end at once; JSON without the event stream.
  StreamClient after(s.port(), "/v1/jobs/" + id + "/events", {{"Accept", "text/event-stream"}});
  REQUIRE(after.wait_closed(10000));
  CHECK(parse_sse(after.body()).size() == 2);
  CHECK(s.get("/v1/jobs/" + id + "/events").json()["state"] == "succeeded");
}

TEST_CASE("cancel and deadline end a job and store nothing", "[http][jobs]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  const json before = model(s, "Gedeck_Ende");
  SECTION("cancel while running, and a queued job behind it") {
    const std::string running = submit(s, "Gedeck_Ende", slow());
    const std::string queued = submit(s, "Gedeck_Ende", slow());
    wait_searching(s, running);
    const auto q = s.post_json("/v1/jobs/" + queued + "/cancel", "{}");
    REQUIRE(q.status == 200);
    CHECK(q.json()["state"] == "cancelled");  // at once
    REQUIRE(s.post_json("/v1/jobs/" + running + "/cancel", "{}").status == 200);
    const json r = wait_ended(s, running, 30);
    CHECK(r["state"] == "cancelled");
    CHECK(r["result"].is_null());
    CHECK(s.post_json("/v1/jobs/" + running + "/cancel", "{}").status == 409);
  }
  SECTION("a deadline") {
    json body = slow();
    body["deadline_s"] = 1;
    const std::string id = submit(s, "Gedeck_Ende", body);
    const json r = wait_ended(s, id, 60);
    CHECK(r["state"] == "failed");
    CHECK(r["error"]["status"] == 503);
    CHECK(r["error"]["detail"].get<std::string>().find("deadline_s") != std::string::npos);
  }
  CHECK(model(s, "Gedeck_Ende") == before);
}

TEST_CASE("a job cut short by a restart runs again, or ends interrupted with --no-resume",
          "[http][jobs][restart]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  std::string id;
  {
    TestServer s({"--db", db});
    id = submit(s, "Gedeck_Ende", slow());
    wait_searching(s, id);
    CHECK(s.stop() == 0);  // the job is stopped, not ended
  }
  SECTION("resumed") {
    TestServer s({"--db", db});
    const json j = s.get("/v1/jobs/" + id).json();
    CHECK((j["state"] == "queued" || j["state"] == "running"));
    CHECK(j["progress"].value("interrupted", false));
    wait_searching(s, id);
    const json again = s.get("/v1/jobs/" + id).json();
    CHECK(again["attempts"] == 2);
    CHECK(again["progress"].value("interrupted", false));
    REQUIRE(s.post_json("/v1/jobs/" + id + "/cancel", "{}").status == 200);
    CHECK(wait_ended(s, id, 30)["state"] == "cancelled");
  }
  SECTION("not resumed") {
    TestServer s({"--db", db, "--no-resume"});
    const json j = s.get("/v1/jobs/" + id).json();
    CHECK(j["state"] == "failed");
    CHECK(j["progress"].value("interrupted", false));
    CHECK(j["error"]["detail"].get<std::string>().find("--no-resume") != std::string::npos);
  }
}

TEST_CASE("bad learning parameters are refused before a job exists, naming the field",
          "[http][jobs][validation]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  const auto refused = [&](const json& body, const std::string& pointer,
                           const std::string& category = "Spuelkorb_3") {
    const auto r = s.post_json("/v1/scene-categories/" + category + "/model", body.dump());
    INFO(body.dump() << " -> " << r.body);
    CHECK(r.status == 422);
    if (r.status == 422) CHECK(r.json()["pointer"] == pointer);
  };
  const auto with = [](json patch) {
    json b = quick();
    b.update(patch);
    return b;
  };
  refused({{"trainer", "genetic"}}, "/trainer");
  refused(with({{"search", "tabu"}}), "/search");
  refused(with({{"alpha", -1}}), "/alpha");
  refused(with({{"gamma", 1e9}}), "/gamma");
  refused(with({{"test_sets", 3}}), "/test_sets");
  refused(with({{"max_evaluations", 0}}), "/max_evaluations");
  refused(with({{"deadline_s", 0.1}}), "/deadline_s");
  refused(with({{"cooling", 1.0}}), "/cooling");
  refused(with({{"start", "given"}}), "/start");
  refused(with({{"seed", -4}}), "/seed");
  refused(with({{"use_clustering", false}}), "/use_clustering");  // the heuristic's
  CHECK(s.post_json("/v1/scene-categories/nope/model", quick().dump()).status == 404);
  REQUIRE(s.post_json("/v1/scene-categories", R"({"name":"empty"})").status == 201);
  CHECK(s.post_json("/v1/scene-categories/empty/model", quick().dump()).status == 409);
  CHECK(s.get("/v1/jobs").json()["jobs"].empty());  // no job was made for any of them
  CHECK(s.get("/v1/jobs/j-000000000000").status == 404);
  CHECK(s.post_json("/v1/jobs/j-000000000000/cancel", "{}").status == 404);
  CHECK(s.get("/v1/jobs?limit=0").status == 422);
}

TEST_CASE("a full job queue answers 429 and keeps what it has", "[http][jobs]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  std::vector<std::string> ids;
  for (int i = 0; i < 17; ++i) ids.push_back(submit(s, "Gedeck_Ende", slow()));
  // One runs, sixteen wait: the next is refused.
  const auto r = s.post_json("/v1/scene-categories/Gedeck_Ende/model", slow().dump());
  CHECK(r.status == 429);
  for (auto it = ids.rbegin(); it != ids.rend(); ++it)
    CHECK(s.post_json("/v1/jobs/" + *it + "/cancel", "{}").status == 200);
  for (const auto& id : ids) CHECK(wait_ended(s, id, 30)["state"] == "cancelled");
  CHECK(s.get("/v1/jobs").json()["jobs"].size() == 17);
}

TEST_CASE("optimised trees recognise, predict and drive a session", "[http][jobs][session]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  for (const char* c : {"Gedeck_Ende", "Gedeck_Schrank_2", "Spuelkorb_3", "gedeck"})
    REQUIRE(wait_ended(s, submit(s, c, quick()))["state"] == "succeeded");
  // A full snapshot of a category is recognised as a whole by its optimised tree.
  const auto demos = s.get("/v1/scene-categories/gedeck/demonstrations").json()["demonstrations"];
  const auto demo = s.get("/v1/scene-categories/gedeck/demonstrations/" +
                          std::to_string(demos[0]["id"].get<long long>()))
                        .json();
  json objects = json::array();
  for (const auto& o : demo["snapshots"][0]["objects"])
    objects.push_back({{"type", o["type"]}, {"id", o["id"]}, {"pose", o["pose"]}});
  const auto rec =
      s.post_json("/v1/recognize", json{{"objects", objects}, {"categories", {"gedeck"}}}.dump());
  REQUIRE(rec.status == 200);
  REQUIRE(!rec.json()["instances"].empty());
  CHECK(rec.json()["instances"][0]["confidence"].get<double>() > 0.9);
  // One object dropped: it is predicted near where it was.
  const json missing = objects[0];
  objects.erase(0);
  const auto pred = s.post_json(
      "/v1/predict", json{{"objects", objects}, {"categories", {"gedeck"}}, {"seed", 3}}.dump());
  REQUIRE(pred.status == 200);
  const json predicted = pred.json();
  REQUIRE(!predicted["predictions"].empty());
  double best = 1e9;
  for (const auto& p : predicted["predictions"]) {
    if (p["type"] != missing["type"]) continue;
    double d = 0;
    for (int i = 0; i < 3; ++i)
      d += std::pow(
          p["pose"]["position"][i].get<double>() - missing["pose"]["position"][i].get<double>(), 2);
    best = std::min(best, std::sqrt(d));
  }
  CHECK(best < 0.1);
  // A session on the optimised trees finds its objects.
  const auto c = s.post_json("/v1/sessions", story_session_request(12).dump());
  REQUIRE(c.status == 201);
  const std::string sid = c.json()["id"];
  REQUIRE(s.request("POST", "/v1/sessions/" + sid + "/run").status == 202);
  json g;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  do {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    g = s.get("/v1/sessions/" + sid).json();
  } while ((g["running"] == true || g["outcome"].is_null()) &&
           std::chrono::steady_clock::now() < end);
  INFO(g.dump().substr(0, 2000));
  CHECK(!g["outcome"].is_null());
  CHECK(g["found_objects"].size() >= 5);
}
