#pragma once
// The project database: one SQLite file in WAL mode (the embedded default) or a PostgreSQL
// database (postgresql://…, a fleet of servers sharing it), with a schema_version table and
// forward migrations (one schema, written for SQLite and translated for PostgreSQL), and a
// small pool of connections for the server's worker threads.
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "storage/connection.hpp"

namespace asr::storage {

constexpr int kSchemaVersion = 9;

class Database {
 public:
  // Opens (creating if needed) and migrates the database at `location`: a SQLite file's path,
  // or a PostgreSQL URL (is_postgres_url), whose database must exist.
  explicit Database(std::string location);
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  // The location as given (a URL with its password): for opening, not for messages.
  const std::string& path() const { return path_; }
  Dialect dialect() const { return dialect_; }
  // For messages and logs: the path, or the URL without its password.
  std::string display_name() const;
  // The bytes it takes: the SQLite file with its write-ahead log, or the PostgreSQL database.
  std::uint64_t size_bytes();
  int schema_version();

  // Room for deletes on a full disk: a file of `bytes` beside the database (<db>.reserve),
  // written now if the disk has room for it and twice as much besides. release_reserve()
  // deletes it (true if there was one): a delete that failed for want of space is retried
  // with it gone. reclaim() then hands the space of deleted rows back (a truncating
  // checkpoint of the write-ahead log, an incremental vacuum). SQLite only: on PostgreSQL
  // the three do nothing (its server manages its disk).
  void keep_reserve(std::uint64_t bytes);
  bool release_reserve();
  void reclaim();

  // A connection leased from the pool; returned to it when the lease dies. (Inside a WriteScope
  // on the same thread: the scope's connection, borrowed.)
  class Lease {
   public:
    Lease(Database* db, std::unique_ptr<Connection> c)
        : db_(db), owned_(std::move(c)), c_(owned_.get()) {}
    explicit Lease(Connection& borrowed) : c_(&borrowed) {}
    Lease(Lease&&) = default;
    ~Lease();
    Connection& operator*() { return *c_; }
    Connection* operator->() { return c_; }

   private:
    Database* db_ = nullptr;
    std::unique_ptr<Connection> owned_;
    Connection* c_;
  };
  Lease acquire();

  // One write transaction (BEGIN IMMEDIATE) around a whole request: while it lives, every
  // acquire() of this database on this thread gets its connection, and every Transaction on it
  // is a savepoint inside it. A check and the write it guards (If-Match) commit together, or
  // neither does; a concurrent writer waits for the commit. Work on other threads that writes
  // to the database must not be waited for inside a scope (it would wait for the scope).
  class WriteScope {
   public:
    explicit WriteScope(Database& db);
    ~WriteScope();  // rolls back unless committed
    WriteScope(const WriteScope&) = delete;
    WriteScope& operator=(const WriteScope&) = delete;
    void commit();

   private:
    friend class Database;
    Database& db_;
    Lease lease_;
    WriteScope* outer_;
    bool done_ = false;
  };

 private:
  std::unique_ptr<Connection> open_connection();
  void migrate(Connection& c);

  std::string path_;
  Dialect dialect_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<Connection>> idle_;
};

// Applies the connection settings every project SQLite connection uses (synchronous=FULL,
// foreign_keys=ON, busy_timeout).
void configure_connection(Connection& c);

// The schema's DDL (written for SQLite) for PostgreSQL: 64-bit integers, identity keys, double
// precision, bytea, byte-order ("C") text, UTC timestamps.
std::string postgres_ddl(std::string_view sqlite_ddl);

}  // namespace asr::storage
