#pragma once
// Runs the real asr-server binary on a temporary SQLite file and an ephemeral loopback port,
// and checks every response of the tests against the OpenAPI contract.
#include <sys/types.h>

#include <string>
#include <vector>

#include "tests/support/http_client.hpp"
#include "tests/support/temp_dir.hpp"

namespace asr::test {

class TestServer {
 public:
  // Starts `asr-server serve --db <dir>/asr.sqlite --port 0 <extra args>`, through `launcher`
  // if given (e.g. {"/usr/bin/prlimit", "--nofile=128:128"}).
  explicit TestServer(std::vector<std::string> extra_args = {},
                      const std::vector<std::string>& launcher = {});
  ~TestServer();
  TestServer(const TestServer&) = delete;
  TestServer& operator=(const TestServer&) = delete;

  unsigned short port() const { return port_; }
  const std::string& db_path() const { return db_path_; }
  std::string access_log_path() const { return dir_.file("access.log"); }
  pid_t pid() const { return pid_; }

  // Sends SIGTERM and waits; returns the exit status (or -signal).
  int stop();
  // Sends SIGKILL and waits.
  void kill_hard();

  // A request whose response must conform to the contract (violations fail the test).
  HttpResult request(const std::string& method, const std::string& target,
                     const std::string& body = "", const std::string& content_type = "",
                     const std::vector<std::pair<std::string, std::string>>& headers = {});
  HttpResult get(const std::string& target) { return request("GET", target); }
  HttpResult post_json(const std::string& target, const std::string& json) {
    return request("POST", target, json, "application/json");
  }
  HttpResult put_json(const std::string& target, const std::string& json) {
    return request("PUT", target, json, "application/json");
  }
  HttpResult del(const std::string& target) { return request("DELETE", target); }

 private:
  TempDir dir_;
  std::string db_path_;
  pid_t pid_ = -1;
  unsigned short port_ = 0;
};

// The server the tests run: ASR_TEST_SERVER_BIN if set (to check another build, e.g. an older
// commit's, against these tests), else the one built with them.
const char* server_binary();

// Starts `asr-server ARGS...` and waits for its "listening on HOST:PORT" line; returns the port.
unsigned short spawn_asr_server(std::vector<std::string> args, pid_t* pid,
                                const std::vector<std::string>& launcher = {});

// A database with story_1 (recordings and models, the world as environment "story_1" with the
// lab map, the object metadata), imported by the real binary into `dir`.
std::string import_story_db(const TempDir& dir);
// The same into the database at `db` (a SQLite file or a PostgreSQL URL).
void import_story_into(const std::string& db);

// A session request on import_story_db's "story_1": the simulated MILD at the recorded start,
// the simple rater, seed 3, at most `max_views` views.
nlohmann::json story_session_request(int max_views);

// Contract check of one response (also used for requests sent without TestServer::request).
void check_contract(const std::string& method, const std::string& target, const HttpResult& r);

}  // namespace asr::test
