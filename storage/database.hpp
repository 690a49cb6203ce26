#pragma once
// The project database: one SQLite file in WAL mode with a schema_version table and forward
// migrations, and a small pool of connections for the server's worker threads.
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "storage/sqlite.hpp"

namespace asr::storage {

constexpr int kSchemaVersion = 5;

class Database {
 public:
  // Opens (creating if needed) and migrates the database at `path`.
  explicit Database(std::string path);
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  const std::string& path() const { return path_; }
  int schema_version();

  // A connection leased from the pool; returned to it when the lease dies.
  class Lease {
   public:
    Lease(Database* db, std::unique_ptr<Connection> c) : db_(db), c_(std::move(c)) {}
    Lease(Lease&&) = default;
    ~Lease();
    Connection& operator*() { return *c_; }
    Connection* operator->() { return c_.get(); }

   private:
    Database* db_;
    std::unique_ptr<Connection> c_;
  };
  Lease acquire();

 private:
  std::unique_ptr<Connection> open_connection();
  void migrate(Connection& c);

  std::string path_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<Connection>> idle_;
};

// Applies the connection settings every project connection uses (WAL, synchronous=FULL,
// foreign_keys=ON, busy_timeout).
void configure_connection(Connection& c);

}  // namespace asr::storage
