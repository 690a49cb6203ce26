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
  const std::string id =
      a.post_json("/v1/sessions", story_session_request(200).dump()).json()["id"];
  REQUIRE(a.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (b.get("/v1/sessions/" + id).json()["steps"].get<int>() < 2 &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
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
