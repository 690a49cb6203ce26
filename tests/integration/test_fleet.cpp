// Several servers on one PostgreSQL database (issue 29): a session's run survives the SIGKILL of
// the server running it (another takes it over by its lease and ends it as an undisturbed run
// does), event streams on a third server follow the whole run, and one Idempotency-Key sent to
// every server at once creates one session. Real processes on loopback: a throw-away cluster
// (scripts/postgres-cluster.sh) and three asr-server instances.
#include <catch2/catch.hpp>
#include <chrono>
#include <future>
#include <set>
#include <thread>

#include "storage/database.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/robot_support.hpp"
#include "tests/support/stream_client.hpp"
#include "tests/support/test_database.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {

// A database on the throw-away cluster with story_1 imported.
std::string story_fleet_database() {
  const std::string url = fresh_postgres_database();
  import_story_into(url);
  return url;
}

std::vector<std::string> fleet_args(const std::string& url, const std::string& name) {
  return {"--db", url, "--instance-id", name, "--session-lease-seconds", "3"};
}

// Three servers on one fresh story_1 database.
struct Fleet {
  std::string url = story_fleet_database();
  TestServer a{fleet_args(url, "a")}, b{fleet_args(url, "b")}, c{fleet_args(url, "c")};
};

// Polls `s` until the session has finished and no server runs it (at most `seconds`).
json wait_finished(TestServer& s, const std::string& id, int seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while (std::chrono::steady_clock::now() < until) {
    auto g = s.get("/v1/sessions/" + id);
    REQUIRE(g.status == 200);
    if (g.json()["state"] == "FINISHED" && g.json()["running"] == false) return g.json();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  FAIL("session " << id << " did not finish within " << seconds << " s");
  return {};
}

}  // namespace

TEST_CASE(
    "fleet: the server running a session is killed, another takes it over and ends it as "
    "an undisturbed run does, and a stream on a third follows the whole run",
    "[http][fleet]") {
  ASR_SKIP_WITHOUT_POSTGRES();
  Fleet fleet;
  auto &a = fleet.a, &b = fleet.b, &c = fleet.c;
  const std::string body = story_session_request(12).dump();

  // The undisturbed run, on b.
  const std::string ref = b.post_json("/v1/sessions", body).json()["id"];
  REQUIRE(b.request("POST", "/v1/sessions/" + ref + "/run").status == 202);
  const json reference = wait_finished(c, ref, 300);  // read on another server

  // The same session created on a, run on a; a stream on c; a killed after a few steps.
  const std::string id = a.post_json("/v1/sessions", body).json()["id"];
  REQUIRE(a.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  StreamClient stream(c.port(), "/v1/sessions/" + id + "/events",
                      {{"Accept", "text/event-stream"}});
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  int steps = 0;
  while (steps < 4 && std::chrono::steady_clock::now() < until) {
    steps = b.get("/v1/sessions/" + id).json()["steps"].get<int>();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  REQUIRE(steps >= 4);
  a.kill_hard();
  const auto killed = b.get("/v1/sessions/" + id).json();
  CHECK(killed["state"] != "FINISHED");  // killed mid-run, not after it

  const json done = wait_finished(b, id, 300);
  CHECK(done["outcome"] == reference["outcome"]);
  CHECK(done["steps"] == reference["steps"]);
  CHECK(done["statistics"]["views"] == reference["statistics"]["views"]);
  CHECK(done["found_objects"] == reference["found_objects"]);
  CHECK(c.get("/v1/sessions/" + id).json() == b.get("/v1/sessions/" + id).json());

  // The stream on c saw every event once, in order, and ended with the run.
  REQUIRE(stream.wait_for("event: end", 60000));
  const auto events = b.get("/v1/sessions/" + id + "/events?after=0&limit=10000").json()["events"];
  std::vector<int> seen;
  for (const auto& e : parse_sse(stream.body())) {
    if (e.event != "end" && e.id > 0) seen.push_back(e.id);
  }
  INFO(stream.head() << stream.body().substr(0, 600));
  REQUIRE(seen.size() == events.size());
  for (std::size_t i = 0; i < seen.size(); ++i) CHECK(seen[i] == static_cast<int>(i) + 1);
}

TEST_CASE("fleet: one Idempotency-Key sent to three servers at once creates one session",
          "[http][fleet]") {
  ASR_SKIP_WITHOUT_POSTGRES();
  Fleet fleet;
  auto &a = fleet.a, &b = fleet.b, &c = fleet.c;
  const std::string body = story_session_request(5).dump();
  std::vector<TestServer*> servers = {&a, &b, &c, &a, &b, &c};
  std::vector<std::future<HttpResult>> answers;
  for (auto* s : servers) {
    answers.push_back(std::async(std::launch::async, [s, &body] {
      return s->request("POST", "/v1/sessions", body, "application/json",
                        {{"Idempotency-Key", "fleet-key-1"}});
    }));
  }
  std::set<std::string> created;
  int refused = 0;
  for (auto& f : answers) {
    const auto r = f.get();
    if (r.status == 201) {
      created.insert(r.json()["id"].get<std::string>());
    } else {
      CHECK(r.status == 409);  // its first request still ran
      ++refused;
    }
  }
  CHECK(created.size() == 1);
  CHECK(a.get("/v1/sessions").json()["sessions"].size() == 1);
  // Afterwards every server answers the key with the first answer.
  for (auto* s : {&a, &b, &c}) {
    const auto again = s->request("POST", "/v1/sessions", body, "application/json",
                                  {{"Idempotency-Key", "fleet-key-1"}});
    CHECK(again.status == 201);
    CHECK(again.header("idempotent-replayed") == "true");
    CHECK(created.count(again.json()["id"].get<std::string>()) == 1);
  }
}

TEST_CASE(
    "fleet: a cancel sent to another server reaches the server running the session, and "
    "its delete waits for that",
    "[http][fleet]") {
  ASR_SKIP_WITHOUT_POSTGRES();
  Fleet fleet;
  auto &a = fleet.a, &b = fleet.b, &c = fleet.c;
  // A robot the client drives: the session waits on a for its first command's result, so it
  // cannot end before the cancel does (a simulated robot's session may finish first).
  json body = story_session_request(200);
  body["robot"] = {{"adapter", "external"}};
  const std::string id = a.post_json("/v1/sessions", body.dump()).json()["id"];
  REQUIRE(a.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (b.get("/v1/sessions/" + id).json()["pending"].is_null() &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE_FALSE(b.get("/v1/sessions/" + id).json()["pending"].is_null());
  const auto refused = c.del("/v1/sessions/" + id);
  CHECK(refused.status == 409);
  CHECK(refused.json()["detail"].get<std::string>().find("'a'") != std::string::npos);
  const auto step = b.request("POST", "/v1/sessions/" + id + "/step");
  CHECK(step.status == 409);
  REQUIRE(c.request("POST", "/v1/sessions/" + id + "/cancel").status == 200);
  const json done = wait_finished(b, id, 60);
  CHECK(done["outcome"] == "aborted");
  CHECK(done["reason"] == "cancelled");
  CHECK(c.del("/v1/sessions/" + id).status == 204);
  CHECK(a.get("/v1/sessions/" + id).status == 404);
}

namespace {

// The result of a pending command, performed by the sim-robot at `robot_port` (as a client
// that drives its robot would).
json perform(unsigned short robot_port, const json& p) {
  if (p["kind"] == "state")
    return {
        {"state",
         {{"configuration", http_request(robot_port, "GET", "/state").json()["configuration"]}}}};
  if (p["kind"] == "move") {
    json m = http_request(robot_port, "POST", "/move", json{{"goal", p["goal"]}}.dump(),
                          "application/json")
                 .json();
    for (const char* k : {"type", "title", "status", "detail"}) m.erase(k);  // a 422 problem
    return {{"move", m}};
  }
  return {{"detect", http_request(robot_port, "POST", "/detect", json{{"types", p["types"]}}.dump(),
                                  "application/json")
                         .json()}};
}

}  // namespace

TEST_CASE(
    "fleet: a client drives its robot through any server: every server shows the pending "
    "command and takes its result for the server running the session",
    "[http][fleet][robots]") {
  ASR_SKIP_WITHOUT_POSTGRES();
  Fleet fleet;
  auto &a = fleet.a, &b = fleet.b, &c = fleet.c;
  const std::vector<TestServer*> servers = {&a, &b, &c};
  const std::string ref =
      a.post_json("/v1/sessions", story_session_request(12).dump()).json()["id"];
  REQUIRE(a.request("POST", "/v1/sessions/" + ref + "/run").status == 202);
  const json reference = wait_finished(a, ref, 300);

  SimRobotProcess robot(fleet.url, "story_1", "-1.1,-0.34,1.9199,0,-0.6109", 3);
  json body = story_session_request(12);
  body["robot"] = {{"adapter", "external"},
                   {"capabilities", http_request(robot.port(), "GET", "/capabilities").json()}};
  const std::string id = b.post_json("/v1/sessions", body.dump()).json()["id"];
  REQUIRE(b.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  const std::string path = "/v1/sessions/" + id + "/robot-results";
  json done;
  int relayed = 0;
  bool refused_bad = false;
  std::string last_command;
  json last_result;
  for (int i = 0; i < 20000 && done.is_null(); ++i) {
    const json g = servers[i % 3]->get("/v1/sessions/" + id).json();  // read anywhere
    if (g["running"] == false && !g["outcome"].is_null()) {
      done = g;
      break;
    }
    if (g["pending"].is_null()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    const json& p = g["pending"];
    if (p["id"] == last_command) continue;   // shown before its answer reached every server
    TestServer& to = *servers[(i + 1) % 3];  // sent anywhere
    if (&to != &b) ++relayed;
    if (!refused_bad && p["kind"] == "move" && &to != &b) {
      // A bad result is refused by the server running the session, as it would be there.
      const auto bad = to.post_json(
          path, json{{"command_id", p["id"]}, {"result", {{"move", {{"reached", true}}}}}}.dump());
      CHECK(bad.status == 422);
      CHECK(bad.json()["pointer"] == "/result/move/configuration");
      refused_bad = true;
    }
    last_result = perform(robot.port(), p);
    last_command = p["id"];
    const auto posted =
        to.post_json(path, json{{"command_id", last_command}, {"result", last_result}}.dump());
    REQUIRE(posted.status == 200);
    CHECK(posted.json()["duplicate"] == false);
    // Sent again to the next server: a duplicate, wherever it was taken first.
    const auto again = servers[(i + 2) % 3]->post_json(
        path, json{{"command_id", last_command}, {"result", last_result}}.dump());
    CHECK(again.status == 200);
    CHECK(again.json()["duplicate"] == true);
  }
  REQUIRE(!done.is_null());
  CHECK(relayed > 5);
  CHECK(refused_bad);
  CHECK(done["outcome"] == reference["outcome"]);
  CHECK(done["statistics"]["views"] == reference["statistics"]["views"]);
  CHECK(done["found_objects"] == reference["found_objects"]);
  const auto stale = c.post_json(
      path, json{{"command_id", "c0-0"}, {"result", {{"state", {{"configuration", {}}}}}}}.dump());
  CHECK(stale.status == 409);
}

namespace {

// A learning job on Gedeck_Ende that runs for minutes (to kill its server or cancel it).
std::string submit_slow_job(TestServer& s) {
  const json body = {{"trainer", "combinatorial"},
                     {"test_sets", 2000},
                     {"evaluation_snapshots", 200},
                     {"held_out", 100}};
  const auto r = s.post_json("/v1/scene-categories/Gedeck_Ende/model", body.dump());
  REQUIRE(r.status == 202);
  return r.json()["id"];
}

// Polls `s` until `done(job)` holds (at most `seconds`).
json wait_job(TestServer& s, const std::string& id, int seconds,
              const std::function<bool(const json&)>& done) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  json j;
  while (std::chrono::steady_clock::now() < until) {
    j = s.get("/v1/jobs/" + id).json();
    if (done(j)) return j;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  FAIL("job " << id << " is still " << j.dump());
  return {};
}

bool job_ended(const json& j) {
  return j["state"] != "queued" && j["state"] != "running";
}

}  // namespace

TEST_CASE(
    "fleet: jobs are leased: a cancel or delete sent to another server reaches the one running "
    "the job, and a job whose server was killed is taken over and run again",
    "[http][fleet][jobs]") {
  ASR_SKIP_WITHOUT_POSTGRES();
  Fleet fleet;
  auto &a = fleet.a, &b = fleet.b, &c = fleet.c;

  // A job on b, cancelled through c: c cannot stop it itself, b does.
  const std::string on_b = submit_slow_job(b);
  wait_job(c, on_b, 60, [](const json& j) { return j["state"] == "running"; });
  const auto refused = c.del("/v1/jobs/" + on_b);
  CHECK(refused.status == 409);
  CHECK(refused.json()["detail"].get<std::string>().find("'b'") != std::string::npos);
  REQUIRE(c.post_json("/v1/jobs/" + on_b + "/cancel", "{}").status == 200);
  CHECK(wait_job(a, on_b, 30, job_ended)["state"] == "cancelled");
  CHECK(c.del("/v1/jobs/" + on_b).status == 204);

  // A job on a, followed by a stream on c; a is killed while it runs.
  const std::string on_a = submit_slow_job(a);
  wait_job(b, on_a, 60, [](const json& j) {
    return j["state"] == "running" && j["progress"].value("phase", "") != "starting";
  });
  StreamClient stream(c.port(), "/v1/jobs/" + on_a + "/events", {{"Accept", "text/event-stream"}});
  a.kill_hard();
  const json again = wait_job(
      b, on_a, 60, [](const json& j) { return j["attempts"] == 2 && j["state"] == "running"; });
  CHECK(again["progress"].value("interrupted", false));
  REQUIRE(b.post_json("/v1/jobs/" + on_a + "/cancel", "{}").status == 200);
  CHECK(wait_job(c, on_a, 30, job_ended)["state"] == "cancelled");
  REQUIRE(stream.wait_for("event: end", 30000));
  CHECK(stream.body().find("\"attempts\":2") != std::string::npos);  // it saw the takeover
  CHECK(stream.body().find("\"state\":\"cancelled\"") != std::string::npos);
}

TEST_CASE(
    "fleet: a server killed and started again under the same instance id gives back what it "
    "held, and its session and job go on",
    "[http][fleet][jobs]") {
  ASR_SKIP_WITHOUT_POSTGRES();
  Fleet fleet;
  auto &a = fleet.a, &b = fleet.b;
  const std::string id = a.post_json("/v1/sessions", story_session_request(12).dump()).json()["id"];
  REQUIRE(a.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  const std::string job = submit_slow_job(a);
  wait_job(b, job, 60, [](const json& j) { return j["state"] == "running"; });
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (b.get("/v1/sessions/" + id).json()["steps"].get<int>() < 2 &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  a.kill_hard();
  // At once, before its leases expire: its heartbeat must not keep them for work it lost.
  TestServer again(fleet_args(fleet.url, "a"));
  const json done = wait_finished(b, id, 120);
  CHECK(done["outcome"].is_string());
  const json rerun = wait_job(
      b, job, 60, [](const json& j) { return j["attempts"] == 2 && j["state"] == "running"; });
  CHECK(rerun["progress"].value("interrupted", false));
  REQUIRE(again.post_json("/v1/jobs/" + job + "/cancel", "{}").status == 200);
  CHECK(wait_job(b, job, 30, job_ended)["state"] == "cancelled");
}

TEST_CASE(
    "fleet, hostile client: 2,000 crafted robot results sent to a server that does not run the "
    "session are each refused naming why, store at most one row, and leave health checks and "
    "the real result unharmed",
    "[http][fleet][robots][hostile]") {
  ASR_SKIP_WITHOUT_POSTGRES();
  Fleet fleet;
  auto &a = fleet.a, &b = fleet.b, &c = fleet.c;
  json body = story_session_request(12);
  body["robot"] = {{"adapter", "external"}};  // no start: the first command asks for the state
  const std::string id = b.post_json("/v1/sessions", body.dump()).json()["id"];
  REQUIRE(b.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  json pending;
  for (int i = 0; i < 5000 && pending.is_null(); ++i) {
    pending = c.get("/v1/sessions/" + id).json()["pending"];
    if (pending.is_null()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  REQUIRE(pending["kind"] == "state");
  const std::string path = "/v1/sessions/" + id + "/robot-results";
  std::vector<std::future<std::pair<int, int>>> workers;
  for (int w = 0; w < 4; ++w) {
    workers.push_back(std::async(std::launch::async, [&, w] {
      int wrong = 0;
      for (int i = 0; i < 500; ++i) {
        const int n = w * 500 + i;
        HttpResult r;
        if (n % 2 == 0) {  // a command that is not pending, up to the 100 characters allowed
          r = c.post_json(path,
                          json{{"command_id", std::string(1 + n % 90, 'c') + std::to_string(n)},
                               {"result", {{"state", {}}}}}
                              .dump());
          wrong += r.status != 409;
        } else {  // the pending command with a bad configuration, relayed to b and refused
          r = c.post_json(
              path, json{{"command_id", pending["id"]},
                         {"result",
                          {{"state",
                            {{"configuration",
                              {{"x", "left-" + std::to_string(n)}, {"y", 0}, {"theta", 0}}}}}}}}
                        .dump());
          wrong += r.status != 422 || r.json()["pointer"] != "/result/state/configuration/x";
        }
      }
      return std::pair{wrong, a.get("/livez").status};
    }));
  }
  for (auto& f : workers) {
    const auto [wrong, live] = f.get();
    CHECK(wrong == 0);
    CHECK(live == 200);
  }
  CHECK(c.get("/livez").status == 200);
  {
    asr::storage::Database db(fleet.url);
    auto conn = db.acquire();
    auto st = conn->prepare("SELECT COUNT(*) FROM session_robot_results WHERE session_id = ?1");
    st.bind(1, id);
    REQUIRE(st.step());
    CHECK(st.column_int(0) <= 1);  // the refused result, replaced by each next one
  }
  // The real result, sent to the same server, is taken.
  const auto ok = c.post_json(
      path, json{{"command_id", pending["id"]},
                 {"result",
                  {{"state", {{"configuration", {{"x", -1.1}, {"y", -0.34}, {"theta", 1.92}}}}}}}}
                .dump());
  CHECK(ok.status == 200);
  CHECK(ok.json()["duplicate"] == false);
  REQUIRE(b.request("POST", "/v1/sessions/" + id + "/cancel").status == 200);
}
