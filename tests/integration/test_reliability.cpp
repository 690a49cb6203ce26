// Hostile and careless load over real HTTP: health checks never wait behind work, a full
// worker queue is refused with 503 and Retry-After, and a stop is a hard limit.
#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <future>
#include <thread>

#include "tests/support/command.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

// A recognition of `n` objects: the story_1 placements repeated with small shifts (several
// seconds of voting for n = 100 on this machine's kind).
std::string heavy_recognition(TestServer& s, int n) {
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
  return json{{"objects", out}}.dump();
}

}  // namespace

TEST_CASE("health checks are answered while every worker computes", "[http][reliability]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--workers", "2"});
  const std::string body = heavy_recognition(s, 100);
  std::vector<std::future<HttpResult>> heavy;
  for (int i = 0; i < 4; ++i)
    heavy.push_back(std::async(std::launch::async, [&] {
      return http_request(s.port(), "POST", "/v1/recognize", body, "application/json");
    }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the workers are busy now
  int answered_while_busy = 0;
  for (int i = 0; i < 20; ++i) {
    for (const char* path : {"/livez", "/readyz", "/metrics"}) {
      const auto r = http_request(s.port(), "GET", path);
      CHECK(r.status == 200);
    }
    const bool still_busy = std::any_of(heavy.begin(), heavy.end(), [](auto& f) {
      return f.wait_for(std::chrono::seconds(0)) != std::future_status::ready;
    });
    answered_while_busy += still_busy ? 1 : 0;
  }
  // Each round of health checks came back before the recognitions did (they queue behind each
  // other on two workers for several seconds).
  CHECK(answered_while_busy == 20);
  for (auto& f : heavy) CHECK(f.get().status == 200);
  const std::string metrics = s.get("/metrics").body;
  CHECK(metrics.find("asr_http_queue_seconds_count ") != std::string::npos);
  CHECK(metrics.find("asr_http_queued_requests 0") != std::string::npos);
}

TEST_CASE("a full worker queue is refused with 503 and Retry-After", "[http][reliability]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--workers", "1", "--max-queued", "1"});
  const std::string body = heavy_recognition(s, 60);
  std::vector<std::future<HttpResult>> calls;
  for (int i = 0; i < 4; ++i) {
    calls.push_back(std::async(std::launch::async, [&] {
      return http_request(s.port(), "POST", "/v1/recognize", body, "application/json");
    }));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  int ok = 0, busy = 0;
  for (auto& f : calls) {
    const auto r = f.get();
    if (r.status == 200) ++ok;
    if (r.status == 503) {
      ++busy;
      CHECK(r.header("retry-after") == "1");
      CHECK(r.content_type == "application/problem+json");
      CHECK(r.json()["detail"].get<std::string>().find("busy") != std::string::npos);
    }
  }
  CHECK(ok >= 1);
  CHECK(busy >= 1);
  CHECK(ok + busy == 4);
  const std::string metrics = s.get("/metrics").body;
  CHECK(metrics.find("asr_http_rejected_total " + std::to_string(busy)) != std::string::npos);
}

TEST_CASE("work past its compute deadline is stopped with a 503 naming the limit",
          "[http][reliability]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--compute-deadline", "0.3"});
  const auto r = s.post_json("/v1/recognize", heavy_recognition(s, 100));
  REQUIRE(r.status == 503);
  CHECK(r.header("retry-after") == "1");
  CHECK(r.json()["detail"].get<std::string>().find("compute deadline of 0.3 s") !=
        std::string::npos);
  // The worker is free again and small work still fits the deadline.
  CHECK(s.post_json("/v1/recognize", heavy_recognition(s, 3)).status == 200);
}

TEST_CASE("an import past its deadline is stopped with a 503 naming the limit, nothing stored",
          "[http][reliability]") {
  TempDir dir;
  TestServer s({"--db", dir.file("asr.sqlite"), "--import-deadline", "0.001"});
  const std::string recording = slurp(asr_ros_data("recordings/story_1.sqlite"));
  const auto r = s.request("POST", "/v1/imports", recording, "application/vnd.sqlite3");
  REQUIRE(r.status == 503);
  CHECK(r.json()["detail"].get<std::string>().find("import deadline of 0.001 s") !=
        std::string::npos);
  CHECK(r.json()["detail"].get<std::string>().find("--import-deadline") != std::string::npos);
  CHECK(s.get("/v1/scene-categories").json()["scene_categories"].empty());
  CHECK(std::filesystem::is_empty(dir.file("asr.sqlite") + ".imports"));
}

TEST_CASE("the planner's candidate grid is bounded: a tiny hexagon radius is refused",
          "[http][reliability]") {
  TestServer s;
  const std::string body = R"({"predictions": [{"type": "Cup", "pose": {"position": [2, 0, 0.75],
      "orientation": [1, 0, 0, 0]}, "lines_of_sight": [{"direction": [-1, 0, 0.3], "active": true}]}],
      "robot": {"x": 0, "y": 0, "theta": 0, "pan": 0, "tilt": 0},
      "parameters": {"hex_radius_m": 1e-9}})";
  const auto r = s.post_json("/v1/next-best-view", body);
  CHECK(r.status == 422);
  CHECK(r.json()["pointer"] == "/parameters/hex_radius_m");
  std::string min_too_large = body;
  min_too_large.replace(min_too_large.find("\"hex_radius_m\": 1e-9"), 20,
                        "\"hex_radius_m\": 0.1, \"min_hex_radius_m\": 0.2");
  const auto m = s.post_json("/v1/next-best-view", min_too_large);
  CHECK(m.status == 422);
  CHECK(m.json()["pointer"] == "/parameters/min_hex_radius_m");
}

TEST_CASE("a client that leaves stops its computation", "[http][reliability]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--workers", "1"});
  const std::string body = heavy_recognition(s, 100);
  // Send the request and hang up without waiting for the answer.
  raw_exchange(s.port(),
               "POST /v1/recognize HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
               "Content-Length: " +
                   std::to_string(body.size()) + "\r\n\r\n" + body,
               200);
  // The access log gets the abandoned request's line once its work has stopped: a 503, not the
  // 200 of a recognition computed for nobody.
  json line;
  for (int i = 0; i < 200 && line.is_null(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::ifstream log(s.access_log_path());
    for (std::string text; std::getline(log, text);) {
      const json entry = json::parse(text, nullptr, false);
      if (entry.is_object() && entry["target"] == "/v1/recognize") line = entry;
    }
  }
  REQUIRE(!line.is_null());
  CHECK(line["status"] == 503);
}

TEST_CASE("stopping the server is a hard limit: running work is stopped after the grace",
          "[http][reliability]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--workers", "2", "--shutdown-grace", "1"});
  const std::string body = heavy_recognition(s, 100);
  std::vector<std::future<HttpResult>> heavy;
  for (int i = 0; i < 4; ++i)
    heavy.push_back(std::async(std::launch::async, [&] {
      return http_request(s.port(), "POST", "/v1/recognize", body, "application/json");
    }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t0 = Clock::now();
  CHECK(s.stop() == 0);
  // Four recognitions on two workers take several seconds each; the stop did not wait for them.
  CHECK(Clock::now() - t0 < std::chrono::seconds(4));
  int stopped = 0;
  for (auto& f : heavy) {
    try {
      const auto r = f.get();
      stopped += r.status == 503 ? 1 : 0;
    } catch (const std::exception&) {
      ++stopped;  // the connection closed before an answer: the request did not finish either
    }
  }
  CHECK(stopped >= 2);
}

TEST_CASE("numbers are finite after normalisation and physical, names are path-safe",
          "[http][reliability][validation]") {
  TestServer s;
  // A huge but finite direction is a direction (the diagonal), not an overflow to [0, 0, 0].
  auto t = s.put_json("/v1/object-types/Cup", R"({"lines_of_sight": [[1e308, 1e308, 1e308]]})");
  REQUIRE(t.status / 100 == 2);
  const auto line = s.get("/v1/object-types/Cup").json()["lines_of_sight"][0];
  CHECK(line[0].get<double>() == Approx(1 / std::sqrt(3.0)));
  CHECK(line[2].get<double>() == Approx(1 / std::sqrt(3.0)));
  // Positions beyond a kilometre and detection times beyond a day are refused by name.
  auto far = s.post_json("/v1/recognize", R"({"objects": [{"type": "Cup", "id": "1",
      "pose": {"position": [1e308, 0, 0], "orientation": [1, 0, 0, 0]}}]})");
  CHECK(far.status == 422);
  CHECK(far.json()["pointer"] == "/objects/0/pose/position/0");
  auto slow = s.put_json("/v1/object-types/Plate", R"({"detection_seconds": 1e308})");
  CHECK(slow.status == 422);
  CHECK(slow.json()["pointer"] == "/detection_seconds");
  auto robot = s.post_json("/v1/next-best-view", R"({"predictions": [{"type": "Cup",
      "pose": {"position": [2, 0, 0.75], "orientation": [1, 0, 0, 0]}}],
      "robot": {"x": 1e300, "y": 0, "theta": 0}})");
  CHECK(robot.status == 422);
  CHECK(robot.json()["pointer"] == "/robot/x");
  // A session's required confidence is a confidence.
  auto session = s.post_json("/v1/sessions", R"({"environment": "none",
      "required_scenes": [{"categories": ["a"], "min_confidence": 2}]})");
  CHECK(session.status == 422);
  CHECK(session.json()["pointer"] == "/required_scenes/0/min_confidence");
  // Names that are not path segments.
  for (const char* name : {"..", ".", "%ZZ", " padded", "back\\\\slash"}) {
    INFO(name);
    auto r = s.post_json("/v1/scene-categories", json{{"name", name}}.dump());
    CHECK(r.status == 422);
    CHECK(r.json()["pointer"] == "/name");
  }
  CHECK(s.get("/v1/scene-categories").json()["scene_categories"].empty());
}

TEST_CASE("duplicate keys are refused, parse errors do not echo the body",
          "[http][reliability][validation]") {
  TestServer s;
  auto dup =
      s.put_json("/v1/object-types/Cup", R"({"detection_seconds": 1, "detection_seconds": 2})");
  CHECK(dup.status == 400);
  CHECK(dup.json()["detail"].get<std::string>().find("'detection_seconds'") != std::string::npos);
  CHECK(s.get("/v1/object-types/Cup").status == 404);  // nothing stored
  auto nested = s.post_json("/v1/recognize", R"({"objects": [{"type": "a", "type": "b"}]})");
  CHECK(nested.status == 400);
  auto bad = s.post_json("/v1/recognize", R"({"objects": [secret_token_123]})");
  CHECK(bad.status == 400);
  CHECK(bad.body.find("secret_token_123") == std::string::npos);
  CHECK(bad.json()["detail"].get<std::string>().find("byte") != std::string::npos);
}

TEST_CASE("a map image must be a regular file of bounded size beside its yaml",
          "[cli][reliability]") {
  TempDir dir;
  const auto import_map = [&](const std::string& image) {
    std::ofstream(dir.file("map.yaml"), std::ios::trunc)
        << "image: " << image << "\nresolution: 0.05\norigin: [0, 0, 0]\n"
        << "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    return run_command(std::string(ASR_SERVER_BIN) + " import --db " + dir.file("asr.sqlite") +
                       " " + dir.file("map.yaml") + " 2>&1");
  };
  REQUIRE(::mkfifo(dir.file("fifo.pgm").c_str(), 0600) == 0);  // would block a reader forever
  auto [code, out] = import_map("fifo.pgm");
  CHECK(code != 0);
  CHECK(out.find("not a regular file") != std::string::npos);
  // Names that lead out of the yaml's folder are refused before anything is opened.
  std::filesystem::create_directory(dir.file("sub"));
  std::filesystem::create_symlink("/etc/passwd", dir.file("link.pgm"));
  for (const std::string image : {"/etc/passwd", "../etc/passwd", "sub/../../x.pgm", "link.pgm"}) {
    std::tie(code, out) = import_map(image);
    CHECK(code != 0);
    CHECK(out.find("out of the yaml's folder") + out.find("beside the yaml") !=
          2 * std::string::npos);
    CHECK(out.find("root:") == std::string::npos);
  }
}

TEST_CASE("uploads left by an interrupted import are removed when the server starts",
          "[http][reliability]") {
  TempDir dir;
  const std::string db = dir.file("asr.sqlite");
  std::filesystem::create_directories(db + ".imports");
  std::ofstream(db + ".imports/asr-import-AbC123") << std::string(100000, 'x');
  TestServer s({"--db", db});
  CHECK(!std::filesystem::exists(db + ".imports/asr-import-AbC123"));
  // Imports still work, and leave nothing behind.
  auto r = s.request("POST", "/v1/imports?environment=w",
                     slurp(asr_ros_data("worlds/scene_a_correct.xml")), "application/xml");
  CHECK(r.status == 201);
  CHECK(std::filesystem::is_empty(db + ".imports"));
}

TEST_CASE("sessions are bounded: stored (409), running (429), retention", "[http][reliability]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir), "--max-sessions", "2", "--max-running-sessions", "1",
                "--session-retention-days", "0.00002"});  // ~1.7 s
  const std::string body = story_session_request(40).dump();
  const std::string a = s.post_json("/v1/sessions", body).json()["id"];
  const std::string b = s.post_json("/v1/sessions", body).json()["id"];
  auto third = s.post_json("/v1/sessions", body);
  CHECK(third.status == 409);
  CHECK(third.json()["detail"].get<std::string>().find("limit of 2 sessions") != std::string::npos);
  // One runs; the second may not start until it has ended.
  REQUIRE(s.request("POST", "/v1/sessions/" + a + "/run").status == 202);
  auto busy = s.request("POST", "/v1/sessions/" + b + "/run");
  if (s.get("/v1/sessions/" + a).json()["running"] == true) {
    CHECK(busy.status == 429);
    CHECK(busy.header("retry-after") == "5");
    CHECK(s.request("POST", "/v1/sessions/" + b + "/step").status == 429);
  }
  for (int i = 0; i < 600 && s.get("/v1/sessions/" + a).json()["running"] == true; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  REQUIRE(s.get("/v1/sessions/" + a).json()["outcome"].is_string());
  // Ended sessions past the retention are deleted when the next one is created.
  CHECK(s.del("/v1/sessions/" + b).status == 204);
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  const std::string c = s.post_json("/v1/sessions", body).json()["id"];
  CHECK(s.get("/v1/sessions/" + a).status == 404);
  CHECK(s.get("/v1/sessions/" + c).status == 200);
}

TEST_CASE("problem details do not pass on SQLite's messages about uploads",
          "[http][reliability][validation]") {
  TestServer s;
  const std::string whole = slurp(asr_ros_data("recordings/breakfast_merge.sqlite"));
  for (const std::string& bytes :
       {whole.substr(0, 5000), std::string("SQLite format 3") + std::string(1, '\0') + "junk"}) {
    const auto r = s.request("POST", "/v1/imports", bytes, "application/vnd.sqlite3");
    CHECK(r.status == 422);
    const std::string detail = r.json()["detail"];
    CHECK(detail.find("not a readable SQLite database") != std::string::npos);
    CHECK(detail.find("malformed") == std::string::npos);  // SQLite's wording
    CHECK(detail.find("sql failed") == std::string::npos);
  }
}

TEST_CASE("the sizes that drive cost are capped with a 422 naming the field",
          "[http][reliability][validation]") {
  TestServer s;
  const json pose = {{"position", {0.5, 0, 0.8}}, {"orientation", {1, 0, 0, 0}}};
  // 1001 objects in one recognition (the old limit of 10000 let 100 take 8.8 s).
  json objects = json::array();
  for (int i = 0; i < 1001; ++i) objects.push_back({{"type", "Cup"}, {"id", "1"}, {"pose", pose}});
  auto many = s.post_json("/v1/recognize", json{{"objects", objects}}.dump());
  CHECK(many.status == 422);
  CHECK(many.json()["pointer"] == "/objects");
  // A 700-byte prediction request that asked for 1e5 × 1e5 predictions (3 GB in 19 s before).
  const json one = json::array({{{"type", "Cup"}, {"id", "1"}, {"pose", pose}}});
  auto huge = s.post_json("/v1/predict", json{{"objects", one}, {"sample_size", 100000}}.dump());
  CHECK(huge.status == 422);
  CHECK(huge.json()["pointer"] == "/sample_size");
  auto product = s.post_json(
      "/v1/predict",
      json{{"objects", one}, {"sample_size", 10000}, {"predictions_per_object", 1000}}.dump());
  CHECK(product.status == 422);
  CHECK(product.json()["pointer"] == "/sample_size");
  // A demonstration of more observations than a request may hold (800k took 15 s to store).
  s.post_json("/v1/scene-categories", R"({"name":"big"})");
  json snapshot = json::array();
  for (int i = 0; i < 1000; ++i)
    snapshot.push_back({{"type", "Cup"}, {"id", std::to_string(i)}, {"pose", pose}});
  json snapshots = json::array();
  for (int k = 0; k < 201; ++k) snapshots.push_back({{"objects", snapshot}});
  auto demo = s.request("POST", "/v1/scene-categories/big/demonstrations",
                        json{{"snapshots", snapshots}}.dump(), "application/json");
  CHECK(demo.status == 422);
  CHECK(demo.json()["pointer"] == "/snapshots");
  CHECK(s.get("/v1/scene-categories/big/demonstrations").json()["demonstrations"].empty());
}

namespace {
// kB of the process's peak (VmHWM) or current (VmRSS) resident memory.
long status_kb(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  return -1;
}

// A demonstration of `snapshots` × 10 observations as text; `bad_second` makes the second
// observation's quaternion zero.
std::string demonstration_text(int snapshots, bool bad_second) {
  std::string out = R"({"snapshots":[)";
  for (int s = 0; s < snapshots; ++s) {
    out += s ? R"(,{"objects":[)" : R"({"objects":[)";
    for (int k = 0; k < 10; ++k) {
      const bool zero = bad_second && s == 0 && k == 1;
      out += (k ? "," : "") + std::string(R"({"type":"Cup","id":"c)") + std::to_string(k) +
             R"(","pose":{"position":[0.)" + std::to_string(k) + R"(,0.2,0.3],"orientation":)" +
             (zero ? "[0,0,0,0]" : "[1,0,0,0]") + "}}";
    }
    out += "]}";
  }
  return out + "]}";
}
}  // namespace

TEST_CASE("a large demonstration is decoded as it is parsed: bad ones end early, memory returns",
          "[http][reliability][validation]") {
  TestServer s;
  s.post_json("/v1/scene-categories", R"({"name":"big"})");
  const long before_kb = status_kb(s.pid(), "VmHWM");
  REQUIRE(before_kb > 0);
  // 700,000 observations (~59 MB) with an error in the second: the parse stops there. Before,
  // the whole body became a document first (9.8 s, 841 MB).
  const std::string bad = demonstration_text(70000, true);
  REQUIRE(bad.size() > (55u << 20));
  auto r = s.request("POST", "/v1/scene-categories/big/demonstrations", bad, "application/json");
  CHECK(r.status == 422);
  CHECK(r.json()["pointer"] == "/snapshots/0/objects/1/pose/orientation");
  // The peak holds the body and little more (it was ~600 MB above it).
  const long after_bad_kb = status_kb(s.pid(), "VmHWM");
  CHECK(after_bad_kb - before_kb < 2 * 64 * 1024 + 50 * 1024);
  // The largest demonstration a request may hold is stored; the decoded observations, not a
  // document of the body, are what the parse holds, and the memory goes back afterwards.
  auto ok = s.request("POST", "/v1/scene-categories/big/demonstrations",
                      demonstration_text(20000, false), "application/json");
  REQUIRE(ok.status == 201);
  CHECK(ok.json()["observation_count"] == 200000);
  CHECK(status_kb(s.pid(), "VmHWM") - before_kb < 250 * 1024);
  CHECK(status_kb(s.pid(), "VmRSS") - before_kb < 100 * 1024);
  // (Read without the contract check of TestServer, which takes seconds on 25 MB.)
  auto full = http_request(s.port(), "GET", "/v1/scene-categories/big/demonstrations/1");
  REQUIRE(full.status == 200);
  CHECK(full.json()["snapshots"].size() == 20000);
  CHECK(status_kb(s.pid(), "VmRSS") - before_kb < 100 * 1024);
}
