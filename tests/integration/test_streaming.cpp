// Held-open event streams (server-sent events) over real HTTP: a stream stays open while its
// session runs and ends with `end`, sends heartbeats, resumes from Last-Event-ID, holds no worker
// thread while it waits, drops a client that stops reading, and ends when the server stops.
#include <catch2/catch.hpp>
#include <chrono>
#include <memory>
#include <thread>

#include "tests/support/stream_client.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {

std::string session_request(int max_views) {
  return story_session_request(max_views).dump();
}

std::string events_target(const std::string& id) {
  return "/v1/sessions/" + id + "/events";
}

const std::vector<std::pair<std::string, std::string>> kSse = {{"Accept", "text/event-stream"}};

// A gauge or counter of /metrics (-1 when missing).
double metric(TestServer& s, const std::string& name) {
  const std::string body = s.get("/metrics").body;
  const auto at = body.find("\n" + name + " ");
  return at == std::string::npos ? -1 : std::stod(body.substr(at + name.size() + 2));
}

bool wait_metric(TestServer& s, const std::string& name, double value, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    if (metric(s, name) == value) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

}  // namespace

TEST_CASE("event stream: held open with heartbeats, live events, `end`, Last-Event-ID resume",
          "[http][streaming]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--sse-heartbeat-ms", "200"});
  const std::string id = s.post_json("/v1/sessions", session_request(6)).json()["id"];
  StreamClient live(s.port(), events_target(id), kSse);
  // Idle session: the response stays open and says it is alive.
  REQUIRE(live.wait_for(": heartbeat", 5000));
  REQUIRE(live.wait_for(": heartbeat\n\n: heartbeat", 5000));
  CHECK(live.status() == 200);
  CHECK(live.head().find("Content-Type: text/event-stream") != std::string::npos);
  CHECK(live.head().find("Transfer-Encoding: chunked") != std::string::npos);
  CHECK(!live.closed());
  REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  REQUIRE(live.wait_for("event: end\n", 120000));
  REQUIRE(live.wait_closed(5000));
  CHECK(live.complete());  // the terminal chunk: a clean end, not a dropped connection

  // Exactly the stored events, in order, each once, with the JSON form's data.
  const auto stored = s.get(events_target(id) + "?limit=10000").json()["events"];
  auto streamed = parse_sse(live.body());
  REQUIRE(streamed.back().event == "end");
  CHECK(json::parse(streamed.back().data)["last_event_id"] == stored.back()["id"]);
  streamed.pop_back();
  REQUIRE(streamed.size() == stored.size());
  for (std::size_t i = 0; i < stored.size(); ++i) {
    CHECK(streamed[i].id == stored[i]["id"].get<int>());
    CHECK(streamed[i].event == stored[i]["kind"].get<std::string>());
    CHECK(json::parse(streamed[i].data) == stored[i]);
  }

  // A reconnect with Last-Event-ID gets what came after it, then `end`.
  const int n = static_cast<int>(stored.size());
  StreamClient resumed(s.port(), events_target(id),
                       {{"Accept", "text/event-stream"}, {"Last-Event-ID", std::to_string(n - 3)}});
  REQUIRE(resumed.wait_closed(10000));
  const auto rest = parse_sse(resumed.body());
  REQUIRE(rest.size() == 4);
  CHECK(rest[0].id == n - 2);
  CHECK(rest[2].id == n);
  CHECK(rest[3].event == "end");
  // A bad Last-Event-ID is a problem naming the header.
  auto bad = s.request("GET", events_target(id), "", "",
                       {{"Accept", "text/event-stream"}, {"Last-Event-ID", "x1"}});
  CHECK(bad.status == 422);
  CHECK(bad.json()["pointer"] == "Last-Event-ID");
}

TEST_CASE("event streams hold no worker: 200 open streams, health and compute still answer",
          "[http][streaming]") {
  TempDir dir;
  // Two workers: a stream that held one while waiting would leave nothing after two streams.
  TestServer s({"--db", import_story_db(dir), "--workers", "2"});
  const std::string id = s.post_json("/v1/sessions", session_request(4)).json()["id"];
  std::vector<std::unique_ptr<StreamClient>> streams;
  for (int i = 0; i < 200; ++i) {
    streams.push_back(std::make_unique<StreamClient>(s.port(), events_target(id), kSse));
    REQUIRE(streams.back()->wait_for("retry:", 10000));
  }
  REQUIRE(wait_metric(s, "asr_event_streams_open", 200, 5000));
  CHECK(s.get("/livez").status == 200);
  const auto env = s.get("/v1/environments/story_1?cells=false").json();
  json objects = json::array();
  for (const auto& o : env["objects"])
    objects.push_back({{"type", o["type"]}, {"id", o["id"]}, {"pose", o["pose"]}});
  auto rec = s.post_json("/v1/recognize", json{{"objects", objects}, {"rater", "simple"}}.dump());
  CHECK(rec.status == 200);
  CHECK(!rec.json()["instances"].empty());
  // All of them follow the run to its end.
  REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  const auto events = [&] {
    for (int i = 0; i < 600; ++i) {
      const auto g = s.get("/v1/sessions/" + id).json();
      if (g["state"] == "FINISHED" && g["running"] == false) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return s.get(events_target(id) + "?limit=10000").json()["events"];
  }();
  const std::string last = "id: " + std::to_string(events.back()["id"].get<int>()) + "\n";
  for (auto& c : streams) {
    REQUIRE(c->wait_for("event: end\n", 60000));
    CHECK(c->body().find(last) != std::string::npos);
  }
  streams.clear();
  CHECK(wait_metric(s, "asr_event_streams_open", 0, 5000));
}

TEST_CASE("a client that stops reading is dropped, the others are not", "[http][streaming]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--stream-write-timeout-ms", "1000",
                "--stream-send-buffer", "4096"});
  const std::string id = s.post_json("/v1/sessions", session_request(30)).json()["id"];
  REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  for (int i = 0; i < 600 && s.get("/v1/sessions/" + id).json()["running"] == true; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  // The stored events are far more than the client's 4 KB receive buffer and the server's 4 KB
  // send buffer hold.
  INFO("stored events: " << s.get(events_target(id) + "?limit=10000").body.size() << " bytes");
  REQUIRE(s.get(events_target(id) + "?limit=10000").body.size() > 100000);
  CHECK(metric(s, "asr_http_streams_dropped_total") == 0);
  StreamClient stalled(s.port(), events_target(id), kSse, 4096);  // never reads
  StreamClient reader(s.port(), events_target(id), kSse);
  REQUIRE(reader.wait_for("event: end\n", 30000));
  CHECK(wait_metric(s, "asr_http_streams_dropped_total", 1, 20000));
  CHECK(wait_metric(s, "asr_event_streams_open", 0, 5000));
  CHECK(s.get("/livez").status == 200);
}

TEST_CASE("stopping the server ends open streams instead of waiting for them",
          "[http][streaming]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--shutdown-grace", "60"});
  const std::string id = s.post_json("/v1/sessions", session_request(4)).json()["id"];
  std::vector<std::unique_ptr<StreamClient>> streams;
  for (int i = 0; i < 5; ++i) {
    streams.push_back(std::make_unique<StreamClient>(s.port(), events_target(id), kSse));
    REQUIRE(streams.back()->wait_for("retry:", 5000));
  }
  const auto t0 = std::chrono::steady_clock::now();
  CHECK(s.stop() == 0);
  // Well before the 60 s grace: the streams were ended, not waited for.
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30));
  for (auto& c : streams) {
    CHECK(c->wait_closed(5000));
    CHECK(c->complete());
  }
}

TEST_CASE("the viewer is served at /ui from the build's web folder", "[http][viewer]") {
  TestServer s;
  auto bare = s.get("/ui");  // documented: checked against the contract
  CHECK(bare.status == 200);
  auto index = http_request(s.port(), "GET", "/ui/");
  REQUIRE(index.status == 200);
  CHECK(index.content_type == "text/html; charset=utf-8");
  CHECK(index.body.find("<title>ASR viewer</title>") != std::string::npos);
  CHECK(index.header("content-security-policy").find("default-src 'self'") != std::string::npos);
  auto script = http_request(s.port(), "GET", "/ui/reducer.js");
  CHECK(script.status == 200);
  CHECK(script.content_type == "text/javascript; charset=utf-8");
  // Nothing but the files found at start: no way out of the folder.
  for (const char* t : {"/ui/../CMakeCache.txt", "/ui/%2e%2e/CMakeCache.txt", "/ui/nope.js",
                        "/ui//etc/passwd", "/ui/vendor/../../asr-server"}) {
    INFO(t);
    auto r = http_request(s.port(), "GET", t);
    CHECK(r.status == 404);
    CHECK(r.content_type == "application/problem+json");
  }
  CHECK(http_request(s.port(), "POST", "/ui/", "{}", "application/json").status == 405);
  auto head = http_request(s.port(), "HEAD", "/ui/");
  CHECK(head.status == 200);
  CHECK(head.body.empty());
}

TEST_CASE("without viewer files /ui says how to get them", "[http][viewer]") {
  TempDir empty;
  TestServer s({"--web-root", empty.path()});
  auto r = http_request(s.port(), "GET", "/ui/");
  CHECK(r.status == 404);
  CHECK(r.body.find("--web-root") != std::string::npos);
  CHECK(s.get("/livez").status == 200);
}
