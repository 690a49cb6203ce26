#include "tests/support/test_server.hpp"

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "tests/contract/openapi_validator.hpp"

extern char** environ;

namespace asr::test {

const char* server_binary() {
  const char* other = std::getenv("ASR_TEST_SERVER_BIN");
  return other && *other ? other : ASR_SERVER_BIN;
}

unsigned short spawn_asr_server(std::vector<std::string> args, pid_t* pid,
                                const std::vector<std::string>& launcher) {
  int out[2];
  if (::pipe(out) != 0) throw std::runtime_error("pipe failed");
  args.insert(args.begin(), server_binary());
  args.insert(args.begin(), launcher.begin(), launcher.end());
  const char* binary = args.front().c_str();
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&fa, out[0]);
  const int rc = posix_spawn(pid, binary, &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(out[1]);
  if (rc != 0) {
    ::close(out[0]);
    throw std::runtime_error("cannot start " + std::string(binary));
  }
  // Read up to the line "... listening on HOST:PORT" (a seeding server prints its reports first).
  // A server that neither says so nor exits within two minutes is a failure, not a wait.
  std::string line, all;
  char c;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(2);
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        give_up - std::chrono::steady_clock::now());
    pollfd p{out[0], POLLIN, 0};
    if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) {
      line += " (no listening line within 2 minutes)";
      break;
    }
    if (::read(out[0], &c, 1) != 1) break;
    if (c != '\n') {
      line += c;
      continue;
    }
    if (line.find("listening on ") != std::string::npos) break;
    all += line + "\n";
    line.clear();
  }
  if (line.find("listening on ") == std::string::npos) line = all + line;
  ::close(out[0]);
  const auto colon = line.rfind(':');
  if (line.find("listening on ") == std::string::npos || colon == std::string::npos) {
    ::kill(*pid, SIGKILL);
    int status = 0;
    ::waitpid(*pid, &status, 0);
    *pid = -1;
    throw std::runtime_error("asr-server " + args[1] + " did not start: '" + line + "'");
  }
  return static_cast<unsigned short>(std::stoi(line.substr(colon + 1)));
}

TestServer::TestServer(std::vector<std::string> extra_args,
                       const std::vector<std::string>& launcher)
    : db_path_(dir_.file("asr.sqlite")) {
  std::vector<std::string> args = {
      "serve", "--db", db_path_, "--port", "0", "--access-log", dir_.file("access.log")};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  port_ = spawn_asr_server(args, &pid_, launcher);
}

TestServer::~TestServer() {
  if (pid_ > 0) kill_hard();
}

int TestServer::stop() {
  if (pid_ <= 0) return -1;
  ::kill(pid_, SIGTERM);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? -WTERMSIG(status) : -1;
}

void TestServer::kill_hard() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

nlohmann::json story_session_request(int max_views) {
  return {
      {"environment", "story_1"},
      {"robot",
       {{"adapter", "sim"},
        {"start", {{"x", -1.1}, {"y", -0.34}, {"theta", 1.9199}, {"pan", 0}, {"tilt", -0.6109}}}}},
      {"rater", "simple"},
      {"limits", {{"max_views", max_views}}},
      {"seed", 3}};
}

std::string import_story_db(const TempDir& dir) {
  const std::string db = dir.file("story.sqlite");
  import_story_into(db);
  return db;
}

void import_story_into(const std::string& db) {
  const std::string bin = server_binary();
  const std::string cmd =
      bin + " import --db " + db + " " + asr_ros_data("recordings/story_1.sqlite") + " " +
      asr_ros_data("worlds/bounding_box_corners.xml") + " " + asr_ros_objects() +
      " > /dev/null && " + bin + " import --db " + db + " --environment story_1 " +
      asr_ros_data("worlds/story_1.xml") + " " +
      asr_ros_data("environment/map_labor_manual_rearranged_anteroom.yaml") + " > /dev/null";
  REQUIRE(std::system(cmd.c_str()) == 0);
}

void check_contract(const std::string& method, const std::string& target, const HttpResult& r) {
  const std::string path = target.substr(0, target.find('?'));
  const auto violations =
      OpenApiValidator::instance().check(method, path, r.status, r.content_type, r.body);
  for (const auto& v : violations) {
    FAIL_CHECK("contract violation: " << v << "\n  body: " << r.body.substr(0, 400));
  }
  // The HTTP conventions of every answer (docs/API.md): Date, X-Request-Id (but on the refusals
  // the HTTP layer sends before a request reaches the application: 408, 413, 431), Location on
  // a 201, no body headers on a 204.
  if (r.header("date").empty()) FAIL_CHECK(method << " " << target << ": no Date header");
  const bool refused_early = r.status == 408 || r.status == 413 || r.status == 431;
  if (!refused_early && r.header("x-request-id").empty())
    FAIL_CHECK(method << " " << target << ": no X-Request-Id");
  if (r.status == 201 && r.header("location").empty())
    FAIL_CHECK(method << " " << target << ": a 201 without Location");
  if (r.status == 204 && (!r.header("content-type").empty() || !r.body.empty()))
    FAIL_CHECK(method << " " << target << ": a 204 with body headers");
}

HttpResult TestServer::request(const std::string& method, const std::string& target,
                               const std::string& body, const std::string& content_type,
                               const std::vector<std::pair<std::string, std::string>>& headers) {
  auto r = http_request(port_, method, target, body, content_type, headers);
  check_contract(method, target, r);
  return r;
}

}  // namespace asr::test
