// Hostile clients, over real HTTP on loopback: thousands of event streams opened and closed
// while other requests run, and sessions read after their models are gone. Each case is a row
// of issue 22 and fails on the server before its fix.
#include <signal.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <set>
#include <thread>

#include "server/http/http_server.hpp"
#include "tests/reliability/hostile_support.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

std::string sse_request(const std::string& id) {
  return "GET /v1/sessions/" + id +
         "/events HTTP/1.1\r\nHost: 127.0.0.1\r\nAccept: text/event-stream\r\n\r\n";
}

// A story_1 session run to its end on `s`.
std::string finished_session(TestServer& s, int max_views) {
  const std::string id =
      s.post_json("/v1/sessions", story_session_request(max_views).dump()).json()["id"];
  REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  const auto until = Clock::now() + std::chrono::minutes(3);
  while (Clock::now() < until && s.get("/v1/sessions/" + id).json()["state"] != "FINISHED")
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  REQUIRE(s.get("/v1/sessions/" + id).json()["state"] == "FINISHED");
  return id;
}

double metric(unsigned short port, const std::string& name) {
  const auto r = http_get_within(port, "/metrics", 5000);
  const auto at = r.body.find("\n" + name + " ");
  return at == std::string::npos ? -1 : std::stod(r.body.substr(at + name.size() + 2));
}

}  // namespace

TEST_CASE("1,000 event streams opened and closed ten times under load: no crash, health answers",
          "[reliability][streams]") {
  const long fds = raise_fd_limit(8192);
  const int streams = fds >= 2600 ? 1000 : static_cast<int>(fds / 2 - 200);
  if (streams < 1000) WARN("descriptor limit " << fds << ": " << streams << " streams per round");
  TempDir dir;
  const std::string db = import_story_db(dir);
  std::string ended;
  {
    // A session that ended before the restart below: not in the next server's memory.
    TestServer first({"--db", db});
    ended = finished_session(first, 8);
    REQUIRE(first.stop() == 0);
  }
  TestServer s({"--db", db, "--max-event-streams", "5000", "--access-log", "off"});
  const std::string live =
      s.post_json("/v1/sessions", story_session_request(400).dump()).json()["id"];
  REQUIRE(s.request("POST", "/v1/sessions/" + live + "/run").status == 202);
  const std::string recognize =
      R"(POST /v1/recognize {"objects":[{"type":"PlateDeep","id":"1","pose":{"position":[0,0,0.7],"orientation":[1,0,0,0]}}]})";
  BackgroundLoad load(s.port(),
                      {"GET /v1/sessions/" + live, recognize, "GET /v1/scene-categories",
                       "GET /v1/sessions/" + ended},
                      2);
  int health_answers = 0, health_misses = 0;
  double slowest_ms = 0;
  for (int round = 0; round < 10; ++round) {
    {
      RawConnections on_live(s.port(), streams / 2, sse_request(live));
      RawConnections on_ended(s.port(), streams - streams / 2, sse_request(ended));
      CHECK(on_live.failed() + on_ended.failed() == 0);
      for (int k = 0; k < 3; ++k) {
        for (const char* path : {"/livez", "/metrics", "/readyz"}) {
          const auto t0 = Clock::now();
          const auto r = http_get_within(s.port(), path, 5000);
          slowest_ms = std::max(
              slowest_ms, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
          (r.status == 200 ? health_answers : health_misses)++;
        }
      }
      REQUIRE(alive(s.pid()));
    }
    // Closed streams leave at once: an ordinary request is served, not queued behind them.
    const auto r = http_get_within(s.port(), "/v1/scene-categories", 5000);
    CHECK(r.status == 200);
  }
  load.stop();
  INFO("slowest health answer " << slowest_ms << " ms");
  CHECK(health_misses == 0);
  CHECK(health_answers == 90);
  CHECK(load.server_errors() == 0);
  CHECK(load.failures() == 0);
  // Every stream has left the server.
  const auto until = Clock::now() + std::chrono::seconds(10);
  while (Clock::now() < until && metric(s.port(), "asr_event_streams_open") != 0)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  CHECK(metric(s.port(), "asr_event_streams_open") == 0);
  CHECK(s.stop() == 0);
}

TEST_CASE("a finished session reads without its models: GET and events after its category is gone",
          "[reliability][sessions]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  std::string id;
  json before;
  std::string events_before;
  {
    TestServer s({"--db", db});
    id = finished_session(s, 6);
    before = s.get("/v1/sessions/" + id).json();
    events_before = s.get("/v1/sessions/" + id + "/events?limit=10000").body;
    // Every category it searched for is deleted.
    const json categories = s.get("/v1/scene-categories").json();  // alive through the loop
    for (const auto& c : categories["scene_categories"])
      REQUIRE(s.del("/v1/scene-categories/" + c["name"].get<std::string>()).status == 204);
    REQUIRE(s.stop() == 0);
  }
  TestServer s({"--db", db});  // not in memory: read from its record
  const auto r = s.get("/v1/sessions/" + id);
  REQUIRE(r.status == 200);
  const json after = r.json();
  for (const char* field : {"state", "outcome", "reason", "steps", "found_objects", "views",
                            "instances", "required_scenes", "statistics", "request"})
    CHECK(after.value(field, json()) == before[field]);
  CHECK(after.value("running", true) == false);
  CHECK(after.value("interrupted", true) == false);
  const auto events = s.get("/v1/sessions/" + id + "/events?limit=10000");
  REQUIRE(events.status == 200);
  CHECK(json::parse(events.body)["events"] == json::parse(events_before)["events"]);
  // Nothing to rebuild for the verbs either: a finished session is a conflict, not a 404.
  CHECK(s.request("POST", "/v1/sessions/" + id + "/run").status == 409);
  CHECK(s.request("POST", "/v1/sessions/" + id + "/cancel").status == 200);
  CHECK(s.del("/v1/sessions/" + id).status == 204);
  CHECK(s.get("/v1/sessions/" + id).status == 404);
}

TEST_CASE(
    "crafted sensing settings: 2,000 session requests with bad detector and motion values, "
    "1,000 long type names and extreme confirmations are each one 4xx naming the field",
    "[http][reliability][hostile]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  const std::string long_name(100000, 'x');
  json huge_range = json::object();
  for (int i = 0; i < 1000; ++i) huge_range["T" + std::to_string(i)] = 1e6;  // beyond 100 m
  const std::vector<std::pair<json, std::string>> crafted = {
      {{{"false_positive_rate", 1e308}}, "/robot/detector/false_positive_rate"},
      {{{"position_noise_m", -1e-300}}, "/robot/detector/position_noise_m"},
      {{{"orientation_noise_rad", 2}}, "/robot/detector/orientation_noise_rad"},
      {{{"preset", long_name}}, "/robot/detector/preset"},
      {{{"range_m", {{long_name, 1.0}}}}, ""},  // the pointer echoes no 100 kB name: checked below
      {{{"range_m", huge_range}}, ""},
      {{{"miss_probability", "0.5"}}, "/robot/detector/miss_probability"},
  };
  const auto t0 = Clock::now();
  for (int i = 0; i < 2000; ++i) {
    json r = story_session_request(3);
    const auto& [detector, pointer] = crafted[i % crafted.size()];
    r["robot"]["detector"] = detector;
    if (i % 11 == 0) r["confirmations"] = i % 2 ? 0 : 1000000;
    if (i % 13 == 0) r["robot"]["motion"] = {{"ptu_noise_rad", 1e300}};
    const auto a = s.post_json("/v1/sessions", r.dump());
    INFO(i << ": " << a.body.substr(0, 300));
    REQUIRE(a.status == 422);
    CHECK(a.body.size() < 2000);  // a long name is cut, never echoed whole
    const std::string at = a.json()["pointer"];
    if (i % 11 == 0)
      CHECK(at == "/confirmations");
    else if (i % 13 == 0 || pointer.empty())
      CHECK(at.rfind("/robot/", 0) == 0);
    else
      CHECK(at == pointer);
    if (i % 200 == 0) CHECK(http_get_within(s.port(), "/livez", 2000).status == 200);
  }
  CHECK(Clock::now() - t0 < std::chrono::minutes(3));
  CHECK(s.get("/v1/sessions").json()["sessions"].empty());  // nothing stored half-way
  CHECK(alive(s.pid()));
}

TEST_CASE(
    "crafted robot capabilities: 2,000 external sessions claiming an exact detector in every "
    "wrong shape are each one 4xx naming the field, and nothing is stored",
    "[http][reliability][hostile]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  json caps = {{"protocol_version", 1}, {"name", "crafted"}};
  // (null is not among them: an optional field that is null reads as absent, codec/json_fields)
  std::vector<json> crafted;
  for (const char* text : {R"("yes")", "1", "1e308", "[true]", R"({"exact": true})"})
    crafted.push_back(json::parse(text));
  crafted.push_back(std::string(100000, 't'));
  const auto t0 = Clock::now();
  for (int i = 0; i < 2000; ++i) {
    json r = story_session_request(3);
    caps["exact_detector"] = crafted[i % crafted.size()];
    r["robot"] = {{"adapter", "external"}, {"capabilities", caps}};
    const auto a = s.post_json("/v1/sessions", r.dump());
    INFO(i << ": " << a.body.substr(0, 300));
    REQUIRE(a.status == 422);
    CHECK(a.body.size() < 2000);  // a 100 kB value is never echoed
    CHECK(a.json()["pointer"] == "/robot/capabilities/exact_detector");
    if (i % 200 == 0) CHECK(http_get_within(s.port(), "/livez", 2000).status == 200);
  }
  CHECK(Clock::now() - t0 < std::chrono::minutes(3));
  CHECK(s.get("/v1/sessions").json()["sessions"].empty());
  CHECK(alive(s.pid()));
}

TEST_CASE(
    "names a body refers to: 3,000 requests naming unknown categories and environments among "
    "1,000 stored long names are each a 422 at the field, /livez answers throughout",
    "[http][reliability][hostile]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  // The database holds many long names, each a near miss of the next: the hints' worst case.
  const auto stored = [](int i) { return std::string(52, 'n') + "_" + std::to_string(100000 + i); };
  for (int i = 0; i < 1000; ++i)
    REQUIRE(s.post_json("/v1/scene-categories", json{{"name", stored(i)}}.dump()).status == 201);
  const std::vector<std::string> crafted = {
      std::string(52, 'n') + "_1000x0",  // one edit from hundreds
      std::string(64, 'N'),              // case and length at the limit
      std::string(200, 'n'),             // the longest a name may be: no hint
      "\xc3\xa9tag\xc3\xa8re",           // UTF-8
      std::string(100000, 'n')};         // never echoed: the field's length limit
  const auto t0 = Clock::now();
  for (int i = 0; i < 3000; ++i) {
    const std::string& name = crafted[i % crafted.size()];
    HttpResult a;
    std::string pointer;
    switch (i % 3) {
      case 0:
        a = s.post_json("/v1/recognize",
                        json{{"objects", json::array()}, {"categories", {name}}}.dump());
        pointer = "/categories/0";
        break;
      case 1: {
        json r = story_session_request(3);
        r["environment"] = name;
        a = s.post_json("/v1/sessions", r.dump());
        pointer = "/environment";
        break;
      }
      default: {
        json r = story_session_request(3);
        r["categories"] = {"gedeck", name};
        a = s.post_json("/v1/sessions", r.dump());
        pointer = "/categories/1";
      }
    }
    INFO(i << ": " << a.body.substr(0, 300));
    REQUIRE(a.status == 422);
    CHECK(a.body.size() < 2000);
    CHECK(a.json()["pointer"] == pointer);
    if (i % 300 == 0) CHECK(http_get_within(s.port(), "/livez", 2000).status == 200);
  }
  CHECK(Clock::now() - t0 < std::chrono::minutes(3));
  CHECK(s.get("/v1/sessions").json()["sessions"].empty());
  CHECK(alive(s.pid()));
}

TEST_CASE(
    "the session list: 2,000 requests with crafted order, after and limit values over 1,000 "
    "sessions are each a page within its limit or a 400 naming the parameter, /livez answers",
    "[http][reliability][hostile]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  for (int i = 0; i < 1000; ++i)
    REQUIRE(s.post_json("/v1/sessions", story_session_request(3).dump()).status == 201);
  const auto encode = [](const std::string& v) { return asr::server::percent_encode(v); };
  const std::vector<std::string> orders = {"newest",
                                           "oldest",
                                           "",
                                           "NEWEST",
                                           "newest ",
                                           std::string(1, '\0'),
                                           "\xff\xfe",
                                           std::string(2000, 'o'),
                                           "newest&order=oldest"};
  const std::vector<std::string> afters = {"",
                                           "~",
                                           std::string(1, '\x01'),
                                           "9999-12-31",
                                           "0000",
                                           std::string(2000, 'z'),
                                           "\xff",
                                           "2026-01-01T00:00:00Z zzzz"};
  const std::vector<std::string> limits = {"1", "3", "1000", "0", "-1", "1001", "1e3", "x", ""};
  const auto t0 = Clock::now();
  for (int i = 0; i < 2000; ++i) {
    const std::string& order = orders[i % orders.size()];
    const std::string& limit = limits[(i / 3) % limits.size()];
    std::string target = "/v1/sessions?order=" + encode(order) + "&limit=" + encode(limit);
    if (i % 2) target += "&after=" + encode(afters[(i / 7) % afters.size()]);
    const auto a = s.get(target);
    INFO(i << " " << target.substr(0, 200) << ": " << a.body.substr(0, 300));
    REQUIRE((a.status == 200 || a.status == 400));
    CHECK(a.body.size() < 2000000);
    if (a.status == 400) {
      const std::string pointer = a.json()["pointer"];
      CHECK((pointer == "order" || pointer == "limit"));
    } else {
      CHECK(a.json()["sessions"].size() <= static_cast<std::size_t>(std::stoi(limit)));
    }
    if (i % 200 == 0) CHECK(http_get_within(s.port(), "/livez", 2000).status == 200);
  }
  // Following `next` from any cursor ends, in either order, and never repeats an item.
  for (const char* order : {"newest", "oldest"}) {
    std::set<std::string> seen;
    std::string next = std::string("/v1/sessions?limit=7&order=") + order;
    int pages = 0;
    while (!next.empty() && pages < 200) {
      const auto page = s.get(next).json();
      for (const auto& item : page["sessions"]) CHECK(seen.insert(item["id"]).second);
      next = page["next"].is_null() ? "" : page["next"].get<std::string>();
      ++pages;
    }
    CHECK(next.empty());
    CHECK(seen.size() == 1000);
  }
  CHECK(Clock::now() - t0 < std::chrono::minutes(3));
  CHECK(alive(s.pid()));
}
