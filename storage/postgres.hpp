#pragma once
// The PostgreSQL backend of storage::Connection (libpq): for a fleet of servers that share one
// database. The stores' `?N` parameters become `$N`; values go as text (blobs as binary bytea)
// and rows come back as text, parsed as the SQLite backend's columns are read. Writes are
// serialised by one transaction-scoped advisory lock (what SQLite's BEGIN IMMEDIATE gives),
// reads see one snapshot (REPEATABLE READ). Failures become StorageError: a full disk Full;
// lock timeouts, serialisation failures and a lost server Busy (503: retry).
#include <string>
#include <string_view>
#include <vector>

#include "storage/connection.hpp"

struct pg_conn;

namespace asr::storage {

// Whether `location` names a PostgreSQL database (postgresql://… or postgres://…) rather than
// a SQLite file.
bool is_postgres_url(std::string_view location);

// `url` with its password (if any) replaced by "***", for messages and logs.
std::string redact_url(std::string_view url);

class PostgresConnection final : public Connection {
 public:
  // Connects (10 s timeout unless the URL sets connect_timeout) and sets the session: UTC,
  // exact doubles, a 10 s lock timeout, no notices.
  explicit PostgresConnection(const std::string& url);
  ~PostgresConnection() override;
  PostgresConnection(const PostgresConnection&) = delete;
  PostgresConnection& operator=(const PostgresConnection&) = delete;

  Dialect dialect() const override { return Dialect::Postgres; }
  void exec(const std::string& sql) override;
  Statement prepare(std::string_view sql) override;
  int changes() const override { return changes_; }
  bool in_transaction() const override;
  void begin(TransactionKind kind) override;
  bool broken() const override;

  // LISTEN on `channel`; then wait_for_notifications returns the payloads sent to it (at most
  // `timeout` of waiting; none when it passed). Throws StorageError when the server is lost.
  void listen(const std::string& channel);
  std::vector<std::string> wait_for_notifications(int timeout_ms);

  pg_conn* raw() { return conn_; }
  void set_changes(int n) { changes_ = n; }

 private:
  pg_conn* conn_ = nullptr;
  int changes_ = 0;
};

// The stores' SQL for PostgreSQL: `?N` outside quotes becomes `$N`.
std::string postgres_parameters(std::string_view sql);

}  // namespace asr::storage
