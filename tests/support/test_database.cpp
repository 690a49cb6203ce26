#include "tests/support/test_database.hpp"

#include <unistd.h>

#include <atomic>
#include <mutex>
#include <stdexcept>

#include "storage/postgres.hpp"
#include "tests/support/command.hpp"

namespace asr::test {

namespace {

class Cluster {
 public:
  Cluster() {
    dir_ = "/tmp/asr-pg-" + std::to_string(::getpid());
    const auto [rc, out] = run_command(script() + " start " + dir_ + " 2>&1");
    // The URL is the line the script prints last (anything before it is a warning).
    const auto at = out.rfind("postgresql://");
    if (rc == 0 && at != std::string::npos) {
      url_ = out.substr(at, out.find('\n', at) - at);
    } else {
      absent_ = rc == 3;
      why_ = rc == 3 ? "no PostgreSQL server binaries (apt-get install postgresql)"
                     : "the throw-away PostgreSQL cluster did not start: " + out;
    }
  }
  ~Cluster() { run_command(script() + " stop " + dir_ + " >/dev/null 2>&1"); }
  Cluster(const Cluster&) = delete;
  Cluster& operator=(const Cluster&) = delete;
  const std::string& url() const { return url_; }
  const std::string& why() const { return why_; }
  bool absent() const { return absent_; }

 private:
  static std::string script() {
    return std::string(ASR_SOURCE_DIR) + "/scripts/postgres-cluster.sh";
  }
  std::string dir_, url_, why_;
  bool absent_ = false;
};

Cluster& cluster() {
  static Cluster c;
  return c;
}

}  // namespace

const char* backend_name(Backend b) {
  return b == Backend::Sqlite ? "SQLite" : "PostgreSQL";
}

std::string postgres_server_url(std::string* why) {
  if (why) *why = cluster().why();
  return cluster().url();
}

std::string fresh_postgres_database() {
  std::string why;
  const std::string server = postgres_server_url(&why);
  if (server.empty()) throw std::runtime_error(why);
  static std::atomic<int> n{0};
  const std::string name = "asr_test_" + std::to_string(++n);
  storage::PostgresConnection c(server);
  c.exec("CREATE DATABASE " + name);
  return server.substr(0, server.rfind('/') + 1) + name;
}

std::string fresh_database(Backend backend, const TempDir& dir, std::string* why) {
  if (backend == Backend::Sqlite) return dir.file("asr.sqlite");
  // Skipped only where PostgreSQL is not installed; a cluster that fails to start fails the test.
  if (cluster().absent()) {
    if (why) *why = cluster().why();
    return "";
  }
  return fresh_postgres_database();
}

}  // namespace asr::test
