// Hostile clients, over real HTTP on loopback: what a request may make the server spend
// (metric series, recognition work, crafted uploads, absurd maps, descriptors) and writes
// that race. Each case is a row of issue 22 and fails on the server before its fix.
#include <sys/mount.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <latch>
#include <thread>

#include "tests/reliability/hostile_support.hpp"
#include "tests/support/command.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// `n` objects of story_1 repeated with small shifts.
std::string story_objects(TestServer& s, int n) {
  const auto env = s.get("/v1/environments/story_1?cells=false").json();
  const auto& objects = env["objects"];
  json out = json::array();
  for (int k = 0; k < n; ++k) {
    const auto& o = objects[static_cast<std::size_t>(k) % objects.size()];
    json pose = o["pose"];
    const int round = k / static_cast<int>(objects.size());
    pose["position"][0] = pose["position"][0].get<double>() + 0.013 * round;
    pose["position"][1] = pose["position"][1].get<double>() + 0.007 * round;
    out.push_back({{"type", o["type"]}, {"id", o["id"]}, {"pose", pose}});
  }
  return out.dump();
}

// Runs the sqlite3 shell on `sql` to make a database file.
void make_sqlite(const std::string& path, const std::string& sql) {
  const std::string script = path + ".sql";
  std::ofstream(script) << sql;
  REQUIRE(run_command("sqlite3 " + path + " < " + script).first == 0);
}

// The asr-ros tables an upload needs, with recorded_patterns.name computed by `name_expr` (a
// virtual generated column added after the rows: computed on every read, never on insert).
std::string crafted_recording(const std::string& name_expr, int rows) {
  return "CREATE TABLE recorded_patterns(id INTEGER PRIMARY KEY, n INTEGER);\n"
         "WITH RECURSIVE k(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM k WHERE i < " +
         std::to_string(rows) +
         ") INSERT INTO recorded_patterns(id, n) SELECT i, i FROM k;\n"
         "ALTER TABLE recorded_patterns ADD COLUMN name TEXT GENERATED ALWAYS AS (" +
         name_expr +
         ") VIRTUAL;\n"
         "CREATE TABLE recorded_sets(id INTEGER PRIMARY KEY, patternId INTEGER);\n"
         "CREATE TABLE recorded_objects(id INTEGER PRIMARY KEY, type TEXT, observedId TEXT, "
         "setId INTEGER, px REAL, py REAL, pz REAL, qw REAL, qx REAL, qy REAL, qz REAL);\n";
}

}  // namespace

TEST_CASE("metric labels are bounded: 5,000 unique 6,000-character methods add one series",
          "[reliability][metrics]") {
  ::setenv("ASR_TOKENS", "read:reader-token", 1);
  TestServer s;
  ::unsetenv("ASR_TOKENS");
  const long rss_before = rss_kib(s.pid());
  for (int i = 0; i < 5000; ++i) {
    std::string method = "M" + std::to_string(i);
    method += std::string(6000 - method.size(), 'X');
    const std::string answer = raw_exchange(
        s.port(), method + " /v1/sessions HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n", 5000);
    REQUIRE(answer.rfind("HTTP/1.1 401", 0) == 0);
  }
  const auto metrics = http_get_within(s.port(), "/metrics", 5000);
  REQUIRE(metrics.status == 200);
  CHECK(metrics.body.size() < 64 * 1024);
  CHECK(metrics.body.find("XXXXXXXX") == std::string::npos);
  CHECK(metrics.body.find("method=\"other\",status=\"401\"} 5000") != std::string::npos);
  CHECK(rss_kib(s.pid()) - rss_before < 30 * 1024);
}

TEST_CASE(
    "unknown fields cost what they weigh: 2,000 bodies of long, near-miss and countless "
    "unknown keys are each one short 422, health answers",
    "[reliability][validation]") {
  TestServer s;
  const long rss_before = rss_kib(s.pid());
  const std::string long_key(100000, 'd');  // no typo of anything: never compared at length
  json many = {{"name", "x"}};
  for (int k = 0; k < 5000; ++k) many["descripton" + std::to_string(k)] = k;
  const std::vector<std::string> bodies = {
      json{{"name", "x"}, {long_key, 1}}.dump(),
      json{{"name", "x"}, {"descripton", "a"}}.dump(),  // a near miss of "description"
      many.dump(),
  };
  std::atomic<int> wrong{0}, amplified{0}, suggested{0};
  std::vector<std::thread> clients;
  for (int t = 0; t < 4; ++t) {
    clients.emplace_back([&, t] {
      for (int i = 0; i < 500; ++i) {
        const std::string& body = bodies[static_cast<std::size_t>(t + i) % bodies.size()];
        const auto r =
            http_request(s.port(), "POST", "/v1/scene-categories", body, "application/json");
        if (r.status != 422) ++wrong;
        if (r.body.size() > body.size() + 1024) ++amplified;
        if (r.body.find("did you mean 'description'?") != std::string::npos) ++suggested;
      }
    });
  }
  for (int i = 0; i < 20; ++i) {
    CHECK(http_get_within(s.port(), "/livez", 5000).status == 200);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (auto& c : clients) c.join();
  CHECK(wrong == 0);
  CHECK(amplified == 0);  // an answer never outweighs its request by more than a problem's frame
  // The near miss and the body whose first unknown key is one say what was meant; the long key
  // does not (the rest of `many` is never looked at: the first unknown field ends the request).
  CHECK(suggested > 0);
  CHECK(suggested < 2000);
  CHECK(s.get("/v1/scene-categories").json()["scene_categories"].empty());  // nothing stored
  CHECK(rss_kib(s.pid()) - rss_before < 60 * 1024);
}

TEST_CASE("If-Match is atomic: of two writers holding one ETag exactly one wins",
          "[reliability][conditional]") {
  TestServer s;
  const auto put = [&](const std::string& etag, double seconds) {
    return http_request(s.port(), "PUT", "/v1/object-types/Cup",
                        json{{"detection_seconds", seconds}}.dump(), "application/json",
                        {{"If-Match", etag}});
  };
  for (int trial = 0; trial < 100; ++trial) {
    REQUIRE(s.put_json("/v1/object-types/Cup", R"({"detection_seconds": 1})").status / 100 == 2);
    const std::string etag = s.get("/v1/object-types/Cup").header("etag");
    std::latch go(2);
    auto a = std::async(std::launch::async, [&] {
      go.arrive_and_wait();
      return put(etag, 2.0);
    });
    auto b = std::async(std::launch::async, [&] {
      go.arrive_and_wait();
      return put(etag, 3.0);
    });
    const int sa = a.get().status, sb = b.get().status;
    INFO("trial " << trial << ": " << sa << " and " << sb);
    REQUIRE(((sa == 200 && sb == 412) || (sa == 412 && sb == 200)));
    const double stored = s.get("/v1/object-types/Cup").json()["detection_seconds"];
    CHECK(stored == (sa == 200 ? 2.0 : 3.0));
  }
  // A delete racing a write: one of them, never both (the write must not bring it back).
  for (int trial = 0; trial < 50; ++trial) {
    REQUIRE(s.put_json("/v1/object-types/Cup", R"({"detection_seconds": 1})").status / 100 == 2);
    const std::string etag = s.get("/v1/object-types/Cup").header("etag");
    std::latch go(2);
    auto del = std::async(std::launch::async, [&] {
      go.arrive_and_wait();
      return http_request(s.port(), "DELETE", "/v1/object-types/Cup", "", "", {{"If-Match", etag}});
    });
    auto write = std::async(std::launch::async, [&] {
      go.arrive_and_wait();
      return put(etag, 2.0);
    });
    const int sd = del.get().status, sw = write.get().status;
    INFO("trial " << trial << ": DELETE " << sd << ", PUT " << sw);
    REQUIRE(((sd == 204 && sw == 412) || (sd == 412 && sw == 200)));
    CHECK(s.get("/v1/object-types/Cup").status == (sd == 204 ? 404 : 200));
  }
}

TEST_CASE("recognition work is bounded: tiny bins and huge answers are a 422 naming the field",
          "[reliability][recognition]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  const std::string few = story_objects(s, 11), many = story_objects(s, 300);
  const auto tiny =
      s.post_json("/v1/recognize", R"({"objects": )" + few + R"(, "bin_size": 1e-12})");
  CHECK(tiny.status == 422);
  CHECK(tiny.json()["pointer"] == "/bin_size");
  // Three at once, each of which kept gigabytes before: refused, and memory stays bounded.
  std::vector<std::future<HttpResult>> calls;
  for (int i = 0; i < 3; ++i)
    calls.push_back(std::async(std::launch::async, [&] {
      return http_request(s.port(), "POST", "/v1/recognize",
                          R"({"objects": )" + many + R"(, "bin_size": 0.01})", "application/json");
    }));
  for (auto& c : calls) {
    const auto r = c.get();
    CHECK(r.status == 422);
    CHECK(r.json()["pointer"] == "/bin_size");
    CHECK(r.body.size() < 2000);
  }
  CHECK(peak_rss_kib(s.pid()) < 1024 * 1024);
  // An answer of more instances than an answer holds names the field that limits it.
  const auto wide =
      s.post_json("/v1/recognize", R"({"objects": )" + few + R"(, "bin_size": 0.01})");
  CHECK(wide.status == 422);
  CHECK(wide.json()["pointer"] == "/max_results_per_category");
  const auto capped =
      s.post_json("/v1/recognize", R"({"objects": )" + few +
                                       R"(, "bin_size": 0.01, "max_results_per_category": 5})");
  REQUIRE(capped.status == 200);
  CHECK(capped.json()["instances"].size() <= 20);  // 4 categories × 5
  CHECK(s.post_json("/v1/recognize", R"({"objects": )" + few + "}").status == 200);
}

TEST_CASE("recognitions fanned out over the compute pool, thousands of connections: health answers",
          "[reliability][recognition]") {
  // Each recognize recognizes its categories side by side on the shared compute pool. Clients
  // that send many at once — 500 complete requests on their own connections, 1,500 that declare
  // a body and stop half-way, and a steady load of recognitions with and without a threshold —
  // must not crash the server, starve its health checks or change an answer.
  const long fds = raise_fd_limit(8192);
  const int slow = fds >= 2600 ? 1500 : static_cast<int>(fds / 2 - 300);
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--access-log", "off"});
  const std::string objects = story_objects(s, 11);
  const std::string body = R"({"objects": )" + objects + "}";
  const auto before = s.post_json("/v1/recognize", body);
  REQUIRE(before.status == 200);
  const auto raw = [](const std::string& b, std::size_t sent) {
    return "POST /v1/recognize HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
           "Content-Length: " +
           std::to_string(b.size()) + "\r\n\r\n" + b.substr(0, sent);
  };
  BackgroundLoad load(s.port(),
                      {"POST /v1/recognize " + body,
                       R"(POST /v1/recognize {"min_confidence": 0.9, "objects": )" + objects + "}"},
                      8);
  int health_answers = 0;
  {
    RawConnections complete(s.port(), 500, raw(body, body.size()));
    RawConnections stalled(s.port(), slow, raw(body, body.size() / 2));
    CHECK(complete.failed() + stalled.failed() == 0);
    for (int k = 0; k < 10; ++k) {
      for (const char* path : {"/livez", "/readyz"}) {
        if (http_get_within(s.port(), path, 5000).status == 200) ++health_answers;
      }
      REQUIRE(alive(s.pid()));
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  load.stop();
  CHECK(health_answers == 20);
  CHECK(load.answered() > 0);
  CHECK(load.server_errors() == 0);
  CHECK(load.failures() == 0);
  CHECK(peak_rss_kib(s.pid()) < 1024 * 1024);
  // The same answer as before the flood.
  const auto after = s.post_json("/v1/recognize", body);
  REQUIRE(after.status == 200);
  CHECK(after.json()["instances"] == before.json()["instances"]);
  CHECK(s.stop() == 0);
}

TEST_CASE("crafted SQLite uploads: no unbounded value is computed, echoed or waited for",
          "[reliability][imports]") {
  TempDir dir;
  const std::string huge = dir.file("huge.sqlite"), slow = dir.file("slow.sqlite");
  make_sqlite(huge, crafted_recording("hex(zeroblob(100000000)) || n", 1));
  make_sqlite(slow, crafted_recording("substr(hex(zeroblob(400000 + n % 2)), 1, 8) || n", 400000));
  TestServer s({"--import-deadline", "2"});
  const auto big = s.request("POST", "/v1/imports", slurp(huge), "application/vnd.sqlite3");
  CHECK(big.status == 422);
  CHECK(big.body.size() < 4096);
  CHECK(peak_rss_kib(s.pid()) < 300 * 1024);
  const auto t0 = Clock::now();
  const auto late = s.request("POST", "/v1/imports", slurp(slow), "application/vnd.sqlite3");
  const double took = seconds_since(t0);
  CHECK(late.status == 503);
  CHECK(late.body.find("import deadline") != std::string::npos);
  CHECK(took < 2 + 5);  // the deadline, not the next 4096th row (17 s for a 5 s deadline)
  CHECK(s.get("/v1/scene-categories").json()["scene_categories"].empty());
}

TEST_CASE("maps are physical, and a session in a huge one can be cancelled while it plans",
          "[reliability][environments]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--shutdown-grace", "5"});
  const auto absurd = s.put_json("/v1/environments/x", R"({"occupancy_grid": {
      "resolution": 1e300, "origin": [-1e308, -1e308], "width": 1, "height": 1, "cells": [0]}})");
  CHECK(absurd.status == 422);
  CHECK(absurd.json()["pointer"] == "/occupancy_grid/resolution");
  const auto far = s.put_json("/v1/environments/x", R"({"occupancy_grid": {
      "resolution": 0.05, "origin": [-1e308, 0], "width": 1, "height": 1, "cells": [0]}})");
  CHECK(far.status == 422);
  CHECK(far.json()["pointer"] == "/occupancy_grid/origin/0");
  const auto beyond = s.put_json("/v1/environments/x", R"({"occupancy_grid": {
      "resolution": 1, "origin": [990, 0], "width": 20, "height": 1, "cells": [0,0,0,0,0,0,0,0,0,0,
      0,0,0,0,0,0,0,0,0,0]}})");
  CHECK(beyond.status == 422);
  CHECK(beyond.json()["pointer"] == "/occupancy_grid/width");
  // The largest map there may be: 2 km across, all free, one object to find.
  const int n = 2000;
  std::string cells;
  cells.reserve(static_cast<std::size_t>(n) * n * 2);
  for (int i = 0; i < n * n; ++i) cells += i ? ",0" : "0";
  const std::string env = R"({"occupancy_grid": {"resolution": 1.0, "origin": [-1000, -1000],
      "width": 2000, "height": 2000, "cells": [)" +
                          cells + R"(]}, "objects": [{"type": "Cup", "id": "1", "pose":
      {"position": [900, 900, 0.8], "orientation": [1, 0, 0, 0]}}]})";
  REQUIRE(s.put_json("/v1/environments/huge", env).status / 100 == 2);
  json session = story_session_request(100);
  session["environment"] = "huge";
  session["mode"] = "direct";
  const std::string id = s.post_json("/v1/sessions", session.dump()).json()["id"];
  REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  std::this_thread::sleep_for(std::chrono::seconds(2));  // deep in the coverage search now
  const auto t0 = Clock::now();
  const auto cancelled = s.request("POST", "/v1/sessions/" + id + "/cancel");
  CHECK(cancelled.status == 200);
  CHECK(seconds_since(t0) < 10);  // hung forever before
  const auto after = s.get("/v1/sessions/" + id).json();
  CHECK(after["outcome"] == "aborted");
  CHECK(after["reason"] == "cancelled");
  const auto stop0 = Clock::now();
  CHECK(s.stop() == 0);
  CHECK(seconds_since(stop0) < 5);  // within the grace: nothing needed the hard stop
}

TEST_CASE("descriptors: 200 idle connections under a limit of 128 leave health answering",
          "[reliability][connections]") {
  TestServer s({}, {"/usr/bin/prlimit", "--nofile=128:128"});
  const double cpu0 = cpu_seconds(s.pid());
  RawConnections idle(s.port(), 200, "");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  // The accept loop waits instead of spinning on EMFILE …
  CHECK(cpu_seconds(s.pid()) - cpu0 < 1.0);
  // … and a new connection takes the place of the oldest idle one.
  int answered = 0;
  for (int i = 0; i < 10; ++i) answered += http_get_within(s.port(), "/livez", 3000).status == 200;
  CHECK(answered == 10);
  CHECK(alive(s.pid()));
}

TEST_CASE("the connection limit: beyond it a waiting connection is closed, else a 503",
          "[reliability][connections]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--max-connections", "20"});
  const std::string id = s.post_json("/v1/sessions", story_session_request(4).dump()).json()["id"];
  {
    // Idle connections make room for new ones.
    RawConnections idle(s.port(), 40, "");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    CHECK(http_get_within(s.port(), "/livez", 3000).status == 200);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  // Held-open streams are not waiting: at the limit, a new connection is answered 503.
  RawConnections streams(s.port(), 20,
                         "GET /v1/sessions/" + id +
                             "/events HTTP/1.1\r\nHost: x\r\nAccept: text/event-stream\r\n\r\n");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto refused = http_get_within(s.port(), "/livez", 3000);
  CHECK(refused.status == 503);
  CHECK(refused.body.find("--max-connections") != std::string::npos);
  streams.close_all();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  CHECK(http_get_within(s.port(), "/livez", 3000).status == 200);
}

TEST_CASE("framing: an unknown transfer coding is refused, a stalled request gets 408",
          "[reliability][http]") {
  TestServer s({"--read-timeout", "1"});
  const std::string te =
      raw_exchange(s.port(),
                   "POST /v1/recognize HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                   "Transfer-Encoding: xchunked\r\nContent-Length: 13\r\n\r\n{\"objects\":[]}");
  CHECK(te.rfind("HTTP/1.1 400", 0) == 0);
  CHECK(te.find("Transfer-Encoding") != std::string::npos);
  const std::string stalled =
      raw_exchange(s.port(), "GET /livez HTTP/1.1\r\nHost: x\r\n", 5000);  // no end of header
  CHECK(stalled.rfind("HTTP/1.1 408", 0) == 0);
  const std::string body_stalled =
      raw_exchange(s.port(),
                   "POST /v1/recognize HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                   "Content-Length: 100\r\n\r\n{\"objects\"",
                   5000);
  CHECK(body_stalled.rfind("HTTP/1.1 408", 0) == 0);
  // An idle connection is closed without a word.
  CHECK(raw_exchange(s.port(), "", 5000).empty());
}

TEST_CASE("one cap for sample_size: sessions take what /v1/predict takes",
          "[reliability][sessions]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  json r = story_session_request(4);
  r["sample_size"] = 100000;
  const auto refused = s.post_json("/v1/sessions", r.dump());
  CHECK(refused.status == 422);
  CHECK(refused.json()["pointer"] == "/sample_size");
  r["sample_size"] = 10000;
  CHECK(s.post_json("/v1/sessions", r.dump()).status == 201);
}

TEST_CASE("a run interrupted by a kill says so and resumes at start to the same outcome",
          "[reliability][sessions]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  json reference, interrupted;
  std::string id;
  {
    TestServer s({"--db", db});
    id = s.post_json("/v1/sessions", story_session_request(30).dump()).json()["id"];
    REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
    const auto until = Clock::now() + std::chrono::minutes(3);
    while (Clock::now() < until && s.get("/v1/sessions/" + id).json()["steps"] < 3)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    s.kill_hard();
  }
  {
    TestServer s({"--db", db, "--no-resume"});
    // The same request run without interruption, for comparison.
    const std::string ref =
        s.post_json("/v1/sessions", story_session_request(30).dump()).json()["id"];
    REQUIRE(s.request("POST", "/v1/sessions/" + ref + "/run").status == 202);
    const auto until = Clock::now() + std::chrono::minutes(3);
    while (Clock::now() < until && s.get("/v1/sessions/" + ref).json()["state"] != "FINISHED")
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    reference = s.get("/v1/sessions/" + ref).json();
    REQUIRE(reference["state"] == "FINISHED");
    interrupted = s.get("/v1/sessions/" + id).json();
    if (interrupted["state"] == "FINISHED") WARN("the run ended before the kill");
    CHECK(interrupted["running"] == false);
    CHECK(interrupted["interrupted"] == (interrupted["state"] != "FINISHED"));
    CHECK(interrupted["resumable"] == (interrupted["state"] != "FINISHED"));
    CHECK(interrupted["outcome"].is_null() == (interrupted["state"] != "FINISHED"));
  }
  TestServer s({"--db", db});  // resumes it by itself
  const auto until = Clock::now() + std::chrono::minutes(3);
  while (Clock::now() < until && s.get("/v1/sessions/" + id).json()["state"] != "FINISHED")
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto resumed = s.get("/v1/sessions/" + id).json();
  REQUIRE(resumed["state"] == "FINISHED");
  CHECK(resumed["interrupted"] == false);
  for (const char* field : {"outcome", "reason", "views", "found_objects", "statistics"}) {
    if (std::string(field) == "statistics") {
      CHECK(resumed[field]["views"] == reference[field]["views"]);
      CHECK(resumed[field]["robot_seconds"] == reference[field]["robot_seconds"]);
    } else {
      CHECK(resumed[field] == reference[field]);
    }
  }
}

TEST_CASE("a full disk: deletes still free space through the API", "[reliability][disk]") {
  TempDir dir;
  const std::string mnt = dir.file("small");
  std::filesystem::create_directory(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=24m") != 0) {
    WARN("cannot mount a small tmpfs here (needs root): skipped");
    return;
  }
  struct Unmount {
    std::string at;
    ~Unmount() { ::umount2(at.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const std::string db = mnt + "/asr.sqlite";
  std::filesystem::copy_file(import_story_db(dir), db);
  TestServer s({"--db", db, "--disk-reserve-mb", "2"});
  REQUIRE(std::filesystem::exists(db + ".reserve"));
  // Fill the disk.
  {
    std::ofstream fill(mnt + "/filler", std::ios::binary);
    const std::string block(1 << 16, 'x');
    while (fill.write(block.data(), static_cast<std::streamsize>(block.size())))
      ;
  }
  json objects = json::array();
  for (int i = 0; i < 1000; ++i)
    objects.push_back({{"type", "Cup"},
                       {"id", std::to_string(i)},
                       {"pose", {{"position", {0, 0, 0}}, {"orientation", {1, 0, 0, 0}}}}});
  json snapshots = json::array();
  for (int k = 0; k < 20; ++k) snapshots.push_back({{"objects", objects}});
  const std::string big = json{{"snapshots", snapshots}}.dump();
  int full = 0;
  for (int i = 0; i < 20 && full == 0; ++i) {
    const auto r = s.post_json("/v1/scene-categories/gedeck/demonstrations", big);
    INFO(r.status << " " << r.body.substr(0, 200));
    CHECK((r.status == 201 || r.status == 507));
    full += r.status == 507;
  }
  REQUIRE(full == 1);
  CHECK(s.del("/v1/scene-categories/Gedeck_Ende").status == 204);
  CHECK(s.get("/v1/scene-categories/Gedeck_Ende").status == 404);
  CHECK(!std::filesystem::exists(db + ".reserve"));
  CHECK(s.stop() == 0);
}

TEST_CASE("stopping with hundreds of connections open exits cleanly, every time",
          "[reliability][connections]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  raise_fd_limit(8192);
  for (int round = 0; round < 5; ++round) {
    TestServer s({"--db", db, "--shutdown-grace", "2"});
    const std::string id =
        s.post_json("/v1/sessions", story_session_request(4).dump()).json()["id"];
    RawConnections idle(s.port(), 300, "");
    RawConnections partial(s.port(), 100, "GET /livez HTTP/1.1\r\nHost: x\r\n");
    RawConnections streams(s.port(), 100,
                           "GET /v1/sessions/" + id +
                               "/events HTTP/1.1\r\nHost: x\r\nAccept: text/event-stream\r\n\r\n");
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    INFO("round " << round);
    CHECK(s.stop() == 0);  // a double free in the connections' teardown aborted it (-6)
  }
}

TEST_CASE("stopping while clients keep connecting exits cleanly, every time",
          "[reliability][connections]") {
  // Connections are accepted on io threads while the drain closes the acceptor: both go through
  // one strand (before, an accept completing during the close was concurrent use of the
  // acceptor; CI saw the server die of SIGSEGV on SIGTERM once). Every eighth stop comes right
  // after the server says it listens, before it runs its loop: the signal is handled from there
  // on (before, SIGTERM's default action ended it with -15).
  for (int round = 0; round < 32; ++round) {
    TestServer s;
    BackgroundLoad load(s.port(), {"GET /livez", "GET /v1/scene-categories"}, 4);
    std::this_thread::sleep_for(std::chrono::milliseconds(5 * (round % 8)));
    INFO("round " << round);
    CHECK(s.stop() == 0);
    load.stop();
  }
}
