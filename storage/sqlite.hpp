#pragma once
// The SQLite backend of storage::Connection (a thin RAII layer over the C API), and what only a
// SQLite file has: opening one read-only or immutable, hardening a connection for a file from
// outside, its tables and columns, an online backup. Every failure becomes asr::StorageError
// carrying the SQLite result code.
#include <cstdint>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "storage/connection.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace asr::storage {

class SqliteConnection final : public Connection {
 public:
  enum class Mode { ReadWriteCreate, ReadOnly, Immutable };
  explicit SqliteConnection(const std::string& path, Mode mode = Mode::ReadWriteCreate);
  ~SqliteConnection() override;
  SqliteConnection(const SqliteConnection&) = delete;
  SqliteConnection& operator=(const SqliteConnection&) = delete;

  Dialect dialect() const override { return Dialect::Sqlite; }
  void exec(const std::string& sql) override;
  Statement prepare(std::string_view sql) override;
  int changes() const override;
  bool in_transaction() const override;
  void begin(TransactionKind kind) override;

  bool table_exists(const std::string& name);
  std::vector<std::string> column_names(const std::string& table);
  sqlite3* raw() { return db_; }

  // For a database file from outside (an upload), as SQLite's guide for untrusted databases
  // says: defensive mode, a schema that is not trusted (its views, triggers and generated
  // columns may call only harmless functions), no triggers or views at all, small limits on
  // the length of strings and blobs, columns, expressions and statements, no memory-mapped
  // I/O, cell checks, and a progress handler that interrupts a statement (SQLITE_INTERRUPT)
  // once `stop` is requested.
  void harden_for_untrusted_file(std::stop_token stop);

 private:
  sqlite3* db_ = nullptr;
  std::stop_token stop_;  // of harden_for_untrusted_file
};

// The longest string or blob a hardened connection reads (SQLITE_LIMIT_LENGTH).
constexpr int kUntrustedMaxLength = 1 << 20;

// Copies the whole database of `source` into a new file at `dest_path` (SQLite's online backup:
// a consistent snapshot, including what is still in the source's write-ahead log).
void backup_database(SqliteConnection& source, const std::string& dest_path);

}  // namespace asr::storage
