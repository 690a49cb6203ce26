// Robots behind the adapter port: the robot protocol served by `asr-server sim-robot`, one
// contract for every adapter, sessions over http and external robots equal to the in-process
// simulator, and what a session does when its robot fails.
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <set>
#include <thread>

#include "engine/common/error.hpp"
#include "robot_adapters/external/external_robot.hpp"
#include "robot_adapters/http/http_robot.hpp"
#include "robot_adapters/protocol/robot_protocol.hpp"
#include "robot_adapters/sim/sim_robot.hpp"
#include "server/service/sim_world.hpp"
#include "storage/database.hpp"
#include "tests/support/command.hpp"
#include "tests/support/robot_support.hpp"
#include "tests/support/test_server.hpp"

using namespace asr;
using namespace asr::test;
using nlohmann::json;

namespace {

constexpr const char* kStart = "-1.1,-0.34,1.9199,0,-0.6109";
const robot::RobotConfiguration kStartConfig{-1.1, -0.34, 1.9199, 0.0, -0.6109};

json session_request(const json& robot, int max_views, int seed = 3) {
  return {{"environment", "story_1"},
          {"robot", robot},
          {"limits", {{"max_views", max_views}}},
          {"seed", seed}};
}

json sim_robot() {
  return {{"adapter", "sim"},
          {"start", {{"x", -1.1}, {"y", -0.34}, {"theta", 1.9199}, {"pan", 0}, {"tilt", -0.6109}}}};
}

json http_robot(const std::string& url, double timeout_s = 10.0, int retries = 2) {
  return {{"adapter", "http"}, {"url", url}, {"timeout_s", timeout_s}, {"retries", retries}};
}

json wait_finished(TestServer& s, const std::string& id, int seconds = 120) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while (std::chrono::steady_clock::now() < end) {
    const auto g = s.get("/v1/sessions/" + id).json();
    if (g["running"] == false && !g["outcome"].is_null()) return g;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  FAIL("the session did not end within " << seconds << " s");
  return {};
}

json run_session(TestServer& s, const json& request) {
  const auto c = s.post_json("/v1/sessions", request.dump());
  INFO(c.body);
  REQUIRE(c.status == 201);
  const std::string id = c.json()["id"];
  REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  return wait_finished(s, id);
}

std::set<std::string> found_keys(const json& session) {
  std::set<std::string> out;
  for (const auto& o : session["found_objects"])
    out.insert(o["type"].get<std::string>() + "/" + o["id"].get<std::string>());
  return out;
}

// The simulated MILD in-process, on the same world as `asr-server sim-robot` builds.
std::unique_ptr<robot_adapters::SimRobot> local_sim(const std::string& db, server::SimWorld* world,
                                                    int seed) {
  storage::Database d(db);
  auto c = d.acquire();
  *world = server::load_sim_world(*c, "story_1", nbv::NbvParameters{}, "/environment");
  robot_adapters::SimOptions o;
  o.seed = static_cast<std::uint64_t>(seed);
  return std::make_unique<robot_adapters::SimRobot>(world->objects, world->types, o, kStartConfig,
                                                    world->grid.get());
}

// What every adapter must do: say what it is, where it is, move, fail to move where it cannot,
// detect what it sees and only what was asked for, and stop.
void adapter_contract(search::RobotPort& port) {
  const auto caps = port.capabilities();
  CHECK(caps.robot.tilt_min_rad < caps.robot.tilt_max_rad);
  CHECK(caps.frustum.ncp_m < caps.frustum.fcp_m);
  const auto s0 = port.state();
  CHECK(s0.configuration.x == Approx(kStartConfig.x));
  CHECK(s0.configuration.theta == Approx(kStartConfig.theta));
  const auto seen = port.detect({"Cup", "PlateDeep", "marker_0", "marker_1", "marker_2", "marker_3",
                                 "marker_4", "marker_5", "marker_6", "Knife", "Fork", "Spoon"});
  CHECK(seen.seconds > 0);
  CHECK(!seen.objects.empty());
  const auto none = port.detect({});
  CHECK(none.objects.empty());
  robot::RobotConfiguration goal = kStartConfig;
  goal.x += 0.2;
  goal.pan = 0.1;
  const auto m = port.move_to(goal);
  CHECK(m.reached);
  CHECK(m.seconds > 0);
  CHECK(port.state().configuration.x == Approx(goal.x));
  CHECK(port.state().configuration.pan == Approx(0.1));
  const auto far = port.move_to({40.0, 40.0, 0.0, 0.0, 0.0});  // outside the map
  CHECK_FALSE(far.reached);
  CHECK(!far.error.empty());
  CHECK(port.state().configuration.x == Approx(goal.x));  // it did not move
  port.stop();
}

// Performs the pending commands of a client-driven robot on `robot` until `done`.
void drive(robot_adapters::ExternalRobot& external, search::RobotPort& robot,
           const std::atomic<bool>& done) {
  namespace rp = robot_protocol;
  while (!done) {
    const auto p = external.pending();
    if (!p) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    json result;
    if (p->kind == robot_adapters::CommandKind::State)
      result = {{"state",
                 {{"configuration",
                   json_fields::write_robot_configuration(robot.state().configuration)}}}};
    else if (p->kind == robot_adapters::CommandKind::Move)
      result = {{"move", rp::write_move_result(robot.move_to(p->goal))}};
    else
      result = {{"detect", rp::write_detection_result(robot.detect(p->types))}};
    REQUIRE(external.submit(p->id, result) == robot_adapters::SubmitOutcome::Accepted);
    CHECK(external.submit(p->id, result) == robot_adapters::SubmitOutcome::AlreadyAccepted);
  }
}

}  // namespace

TEST_CASE("robot adapters: sim, http and external pass the same contract", "[robots]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  server::SimWorld world;
  SECTION("sim") {
    auto sim = local_sim(db, &world, 1);
    adapter_contract(*sim);
    CHECK(sim->capabilities().deterministic);
  }
  SECTION("http, against asr-server sim-robot") {
    SimRobotProcess robot(db, "story_1", kStart, 1);
    robot_adapters::HttpRobot http({robot.url(), 5.0, 1, 0.05, 60});
    adapter_contract(http);
    CHECK_FALSE(http.capabilities().deterministic);
  }
  SECTION("http, with moves long enough to answer 202 and be polled") {
    SimRobotProcess robot(db, "story_1", kStart, 1, 0.3);  // 0.3 s of real time per second
    RobotProxy proxy(robot.port());
    robot_adapters::HttpRobot http({proxy.url(), 40.0, 1, 0.05, 60});
    adapter_contract(http);
    int accepted = 0, polls = 0;
    for (const auto& x : proxy.exchanges()) {
      accepted += x.path == "/move" && x.status == 202;
      polls += x.path.rfind("/operations/", 0) == 0;
      for (const auto& v : robot_protocol_violations(x)) FAIL_CHECK(v);
    }
    CHECK(accepted >= 1);
    CHECK(polls > accepted);
  }
  SECTION("external, driven by a client") {
    auto sim = local_sim(db, &world, 1);
    robot_adapters::ExternalRobot external({sim->capabilities(), kStartConfig, 10.0});
    std::atomic<bool> done{false};
    std::thread client([&] { drive(external, *sim, done); });
    adapter_contract(external);
    done = true;
    client.join();
  }
}

TEST_CASE("robot adapters: failures are robot errors naming the call", "[robots]") {
  using search::RobotError;
  using search::RobotFailure;
  SECTION("http: nobody listens") {
    robot_adapters::HttpRobot http({"http://127.0.0.1:9", 0.5, 1, 0.01, 1});
    try {
      http.state();
      FAIL("no error");
    } catch (const RobotError& e) {
      CHECK(e.failure() == RobotFailure::Unavailable);
      CHECK(e.call() == "GET /capabilities");
      CHECK(std::string(e.what()).find("2 attempts") != std::string::npos);
    }
  }
  SECTION("http: a bad url is the caller's error") {
    CHECK_THROWS_AS(robot_adapters::HttpRobot({"ftp://x", 1, 0, 0, 1}), InvalidArgument);
  }
  SECTION("external: no result within the timeout, then results of the wrong shape") {
    robot_adapters::ExternalRobot external({search::RobotCapabilities{}, kStartConfig, 0.2});
    try {
      external.detect({"Cup"});
      FAIL("no error");
    } catch (const RobotError& e) {
      CHECK(e.failure() == RobotFailure::Unavailable);
    }
    std::thread waiter([&] { CHECK_THROWS_AS(external.move_to(kStartConfig), RobotError); });
    std::optional<robot_adapters::PendingCommand> p;
    for (int i = 0; i < 100 && !p; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      p = external.pending();
    }
    REQUIRE(p);
    CHECK(p->kind == robot_adapters::CommandKind::Move);
    try {
      external.submit(p->id, {{"move", {{"reached", true}, {"seconds", 1}}}});
      FAIL("accepted");
    } catch (const InvalidArgument& e) {
      CHECK(e.pointer() == "/result/move/configuration");
    }
    CHECK(external.submit("c0-0", {{"move", {}}}) == robot_adapters::SubmitOutcome::NotPending);
    waiter.join();  // its wait ends with the timeout
  }
}

TEST_CASE("robot protocol: sim-robot and the http adapter speak robot-protocol.yaml", "[robots]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  SimRobotProcess robot(db, "story_1", kStart, 3);
  RobotProxy proxy(robot.port());
  TestServer s({"--db", db});
  const auto done = run_session(s, session_request(http_robot(proxy.url()), 8));
  CHECK(done["outcome"] != "aborted");
  std::set<std::string> calls;
  for (const auto& x : proxy.exchanges()) {
    calls.insert(x.method + " " + x.path);
    INFO(x.method << " " << x.path << " -> " << x.status);
    CHECK(robot_protocol_violations(x).empty());
    for (const auto& v : robot_protocol_violations(x)) FAIL_CHECK(v);
    if (x.method == "POST") CHECK(!x.request_headers.at("idempotency-key").empty());
  }
  for (const char* c : {"GET /capabilities", "GET /state", "POST /move", "POST /detect"})
    CHECK(calls.count(c) == 1);
  // Bad requests are problems naming the field; a repeated key gets the first answer.
  auto bad = http_request(robot.port(), "POST", "/move", R"({"goal":{"x":"left","y":0,"theta":0}})",
                          "application/json");
  CHECK(bad.status == 422);
  CHECK(bad.json()["pointer"] == "/goal/x");
  bad = http_request(robot.port(), "POST", "/detect", "{}", "application/json");
  CHECK(bad.json()["pointer"] == "/types");
  CHECK(http_request(robot.port(), "GET", "/nowhere").status == 404);
  const std::string goal = R"({"goal":{"x":-0.9,"y":-0.34,"theta":1.9}})";
  const auto first = http_request(robot.port(), "POST", "/move", goal, "application/json",
                                  {{"Idempotency-Key", "k-1"}});
  const auto again = http_request(robot.port(), "POST", "/move", goal, "application/json",
                                  {{"Idempotency-Key", "k-1"}});
  CHECK(first.status == 200);
  CHECK(again.body == first.body);
}

TEST_CASE("sessions: http + sim-robot, external + a client, and sim reach the same result",
          "[robots][sessions]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  TestServer s({"--db", db});
  const auto reference = run_session(s, session_request(sim_robot(), 25));
  SimRobotProcess robot(db, "story_1", kStart, 3);
  const auto over_http = run_session(s, session_request(http_robot(robot.url()), 25));
  // external: this test is the client, forwarding each command to a second sim-robot.
  SimRobotProcess robot2(db, "story_1", kStart, 3);
  // The client tells the session what robot it forwards to: its detector errs (the sim's
  // default), so the session confirms what it finds, as the other two do.
  const json caps = http_request(robot2.port(), "GET", "/capabilities").json();
  REQUIRE(caps["exact_detector"] == false);
  const auto c =
      s.post_json("/v1/sessions",
                  session_request({{"adapter", "external"}, {"capabilities", caps}}, 25).dump());
  REQUIRE(c.status == 201);
  const std::string id = c.json()["id"];
  REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  json external;
  int commands = 0;
  for (int i = 0; i < 20000; ++i) {
    const auto g = s.get("/v1/sessions/" + id).json();
    if (g["running"] == false && !g["outcome"].is_null()) {
      external = g;
      break;
    }
    if (g["pending"].is_null()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    const json& p = g["pending"];
    json result;
    if (p["kind"] == "state")
      result = {{"state",
                 {{"configuration",
                   http_request(robot2.port(), "GET", "/state").json()["configuration"]}}}};
    else if (p["kind"] == "move") {
      const auto a = http_request(robot2.port(), "POST", "/move", json{{"goal", p["goal"]}}.dump(),
                                  "application/json");
      json m = a.json();
      for (const char* k : {"type", "title", "status", "detail"}) m.erase(k);  // a 422 problem
      result = {{"move", m}};
    } else {
      result = {{"detect", http_request(robot2.port(), "POST", "/detect",
                                        json{{"types", p["types"]}}.dump(), "application/json")
                               .json()}};
    }
    const json body = {{"command_id", p["id"]}, {"result", result}};
    const auto posted = s.post_json("/v1/sessions/" + id + "/robot-results", body.dump());
    REQUIRE(posted.status == 200);
    ++commands;
    CHECK(s.post_json("/v1/sessions/" + id + "/robot-results", body.dump()).json()["duplicate"] ==
          true);
  }
  REQUIRE(!external.is_null());
  CHECK(commands > 10);
  // Only an external session takes robot results, and only for its pending command.
  const std::string done_id = id;
  auto late = s.post_json(
      "/v1/sessions/" + done_id + "/robot-results",
      R"({"command_id":"c1-1","result":{"state":{"configuration":{"x":0,"y":0,"theta":0}}}})");
  CHECK(late.status == 409);
  const std::string sim_id = s.get("/v1/sessions?order=oldest").json()["sessions"][0]["id"];
  late = s.post_json(
      "/v1/sessions/" + sim_id + "/robot-results",
      R"({"command_id":"c1-1","result":{"state":{"configuration":{"x":0,"y":0,"theta":0}}}})");
  CHECK(late.status == 409);
  CHECK(late.json()["detail"].get<std::string>().find("only adapter 'external'") !=
        std::string::npos);
  for (const json& other : std::vector<json>{over_http, external}) {
    CHECK(other["outcome"] == reference["outcome"]);
    CHECK(other["statistics"]["views"] == reference["statistics"]["views"]);
    CHECK(found_keys(other) == found_keys(reference));
    const double robot_s = other["statistics"]["robot_seconds"];
    CHECK(robot_s == Approx(reference["statistics"]["robot_seconds"].get<double>()));
  }
}

TEST_CASE("sessions: a failing robot aborts the session resumably, naming the call",
          "[robots][sessions]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  SimRobotProcess robot(db, "story_1", kStart, 3);
  RobotProxy proxy(robot.port());
  TestServer s({"--db", db});
  struct Case {
    RobotFault fault;
    const char* path;
    const char* reason;
  };
  for (const auto& k :
       {Case{RobotFault::Garbage, "/detect", "robot_error: POST /detect: the answer is not JSON"},
        Case{RobotFault::ServerError, "/move",
             "robot_error: POST /move: HTTP 500: injected failure"},
        Case{RobotFault::Slow, "/detect", "robot_unavailable: POST /detect: no answer"}}) {
    INFO(k.reason);
    proxy.set_fault(RobotFault::None);
    const auto c =
        s.post_json("/v1/sessions", session_request(http_robot(proxy.url(), 0.5, 1), 12).dump());
    REQUIRE(c.status == 201);
    const std::string id = c.json()["id"];
    proxy.set_fault(k.fault, k.path);
    const auto t0 = std::chrono::steady_clock::now();
    REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
    const auto failed = wait_finished(s, id, 30);
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(15));  // timeouts hold
    CHECK(failed["outcome"] == "aborted");
    CHECK(failed["reason"].get<std::string>().rfind(k.reason, 0) == 0);
    CHECK(failed["resumable"] == true);
    // The robot is back: run goes on from where it stopped, to an outcome of the search.
    proxy.set_fault(RobotFault::None);
    REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
    const auto resumed = wait_finished(s, id, 60);
    CHECK(resumed["outcome"] != "aborted");
    CHECK(resumed["resumable"] == false);
    CHECK(resumed["steps"].get<int>() > failed["steps"].get<int>());
  }
}

TEST_CASE("sessions: the robot process killed mid-run, then back", "[robots][sessions]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  auto robot = std::make_unique<SimRobotProcess>(db, "story_1", kStart, 3, 0.02);
  const unsigned short port = robot->port();
  TestServer s({"--db", db});
  const auto c =
      s.post_json("/v1/sessions", session_request(http_robot(robot->url(), 1.0, 1), 30).dump());
  const std::string id = c.json()["id"];
  REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  for (int i = 0; i < 400 && s.get("/v1/sessions/" + id).json()["statistics"]["views"] < 3; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  robot->kill_hard();
  const auto failed = wait_finished(s, id, 30);
  CHECK(failed["outcome"] == "aborted");
  CHECK(failed["reason"].get<std::string>().rfind("robot_unavailable: ", 0) == 0);
  CHECK(failed["resumable"] == true);
  const auto listed = s.get("/v1/sessions").json()["sessions"][0];
  CHECK(listed["outcome"] == "aborted");  // saved
  CHECK(listed["steps"] == failed["steps"]);
  // Back on the same port (it starts where it was started; the session asks where it is).
  robot.reset();
  std::unique_ptr<SimRobotProcess> back;
  for (int i = 0; i < 50 && !back; ++i) {
    try {
      back = std::make_unique<SimRobotProcess>(db, "story_1", kStart, 3, 0.0, port);
    } catch (const std::exception&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  REQUIRE(back);
  REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  const auto resumed = wait_finished(s, id, 120);
  CHECK(resumed["outcome"] != "aborted");
  CHECK(resumed["steps"].get<int>() > failed["steps"].get<int>());
}

TEST_CASE("sessions on a robot over http survive a server SIGKILL", "[robots][sessions]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  SimRobotProcess robot(db, "story_1", kStart, 3);
  std::string id;
  {
    TestServer s({"--db", db});
    id = s.post_json("/v1/sessions", session_request(http_robot(robot.url()), 25).dump())
             .json()["id"];
    for (int i = 0; i < 20; ++i)
      REQUIRE(s.request("POST", "/v1/sessions/" + id + "/step").status == 200);
    s.kill_hard();
  }
  TestServer s({"--db", db});
  // Rebuilt from the robot's recorded answers, without calling it; then it goes on live.
  const auto rebuilt = s.get("/v1/sessions/" + id).json();
  CHECK(rebuilt["steps"] == 20);
  REQUIRE(s.request("POST", "/v1/sessions/" + id + "/run").status == 202);
  const auto resumed = wait_finished(s, id);
  const auto reference = run_session(s, session_request(sim_robot(), 25));
  CHECK(resumed["outcome"] == reference["outcome"]);
  CHECK(resumed["statistics"]["views"] == reference["statistics"]["views"]);
  CHECK(found_keys(resumed) == found_keys(reference));
}

TEST_CASE("docs/ROBOTS.md: the curl walkthrough drives an external session as pasted",
          "[robots][docs]") {
  TempDir dir;
  const std::string db = dir.file("demo.sqlite");
  const std::string bin = ASR_SERVER_BIN;
  REQUIRE(std::system(
              (bin + " seed --db " + db + " " + ASR_SOURCE_DIR + "/data/demo-data.txt > /dev/null")
                  .c_str()) == 0);
  SimRobotProcess robot(db, "story_1_all_in_schrank", "-1.1,-0.34,1.92,0,-0.61", 1);
  TestServer s({"--db", db});
  std::ifstream doc(std::string(ASR_SOURCE_DIR) + "/docs/ROBOTS.md");
  std::string line, script;
  bool in_section = false, in_block = false;
  while (std::getline(doc, line)) {
    if (line.starts_with("## Driving a session with curl")) in_section = true;
    if (in_section && !in_block && line == "```sh") {
      in_block = true;
    } else if (in_block && line == "```") {
      break;
    } else if (in_block) {
      script += line + "\n";
    }
  }
  REQUIRE(script.find("robot-results") != std::string::npos);
  std::ofstream(dir.file("walkthrough.sh")) << "set -eu\n" << script;
  const auto [code, out] =
      run_command("ASR=http://127.0.0.1:" + std::to_string(s.port()) + " ROBOT=" + robot.url() +
                  " timeout 300 bash " + dir.file("walkthrough.sh") + " 2>&1");
  INFO(out);
  CHECK(code == 0);
  CHECK(out.find(R"("outcome":"found_all_required_scenes")") != std::string::npos);
}

TEST_CASE("a reused sim-robot repeats a run after POST /reset, and starts off the map are refused",
          "[robots][sessions]") {
  TempDir dir;
  const std::string db = import_story_db(dir);
  TestServer s({"--db", db});
  SimRobotProcess robot(db, "story_1", kStart, 3);
  const auto first = run_session(s, session_request(http_robot(robot.url()), 12));
  // Without a reset the robot stands where the first session left it.
  const auto here = http_request(robot.port(), "GET", "/state").json()["configuration"];
  CHECK(std::hypot(here["x"].get<double>() - kStartConfig.x,
                   here["y"].get<double>() - kStartConfig.y) > 0.01);
  const auto reset = http_request(robot.port(), "POST", "/reset", "", "application/json");
  REQUIRE(reset.status == 200);
  CHECK(reset.json()["seed"] == 3);
  CHECK(reset.json()["configuration"]["x"] == Approx(kStartConfig.x));
  CHECK(reset.json()["configuration"]["tilt"] == Approx(kStartConfig.tilt));
  const auto again = run_session(s, session_request(http_robot(robot.url()), 12));
  CHECK(again["outcome"] == first["outcome"]);
  CHECK(again["statistics"]["views"] == first["statistics"]["views"]);
  CHECK(again["found_objects"] == first["found_objects"]);
  // A start of its own; a start off the map or in an obstacle is the field's mistake.
  const auto elsewhere =
      http_request(robot.port(), "POST", "/reset",
                   R"({"start":{"x":-0.9,"y":-0.3,"theta":0},"seed":7})", "application/json");
  CHECK(elsewhere.status == 200);
  CHECK(elsewhere.json()["configuration"]["x"] == Approx(-0.9));
  auto bad = http_request(robot.port(), "POST", "/reset", R"({"start":{"x":-100,"y":0,"theta":0}})",
                          "application/json");
  CHECK(bad.status == 422);
  CHECK(bad.json()["pointer"] == "/start");
  CHECK(bad.json()["detail"].get<std::string>().find("off the map") != std::string::npos);
  bad = http_request(robot.port(), "POST", "/reset", R"({"seed":-1})", "application/json");
  CHECK(bad.json()["pointer"] == "/seed");
  bad = http_request(robot.port(), "POST", "/reset", R"({"teleport":true})", "application/json");
  CHECK(bad.json()["pointer"] == "/teleport");
  CHECK(http_request(robot.port(), "GET", "/state").json()["configuration"]["x"] == Approx(-0.9));
  // The same rule for a sim session's start: off the map, and on an occupied cell of the map.
  json off = session_request(sim_robot(), 5);
  off["robot"]["start"]["x"] = -100;
  auto refused = s.post_json("/v1/sessions", off.dump());
  CHECK(refused.status == 422);
  CHECK(refused.json()["pointer"] == "/robot/start");
  const json env = s.get("/v1/environments/story_1").json();
  const json& grid = env["occupancy_grid"];
  const double res = grid["resolution"], ox = grid["origin"][0], oy = grid["origin"][1];
  const int width = grid["width"];
  const auto& cells = grid["cells"];
  std::size_t wall = 0;
  while (wall < cells.size() && cells[wall] != 100) ++wall;
  REQUIRE(wall < cells.size());
  json in_wall = session_request(sim_robot(), 5);
  in_wall["robot"]["start"]["x"] = ox + (static_cast<double>(wall % width) + 0.5) * res;
  in_wall["robot"]["start"]["y"] = oy + (static_cast<double>(wall / width) + 0.5) * res;
  refused = s.post_json("/v1/sessions", in_wall.dump());
  CHECK(refused.status == 422);
  CHECK(refused.json()["pointer"] == "/robot/start");
  CHECK(refused.json()["detail"].get<std::string>().find("obstacle") != std::string::npos);
}
