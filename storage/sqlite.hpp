#pragma once
// A thin RAII layer over the SQLite C API: connections, prepared statements, transactions.
// Every failure becomes asr::StorageError carrying the SQLite result code.
#include <cstdint>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace asr::storage {

class Statement;

class Connection {
 public:
  enum class Mode { ReadWriteCreate, ReadOnly, Immutable };
  explicit Connection(const std::string& path, Mode mode = Mode::ReadWriteCreate);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void exec(const std::string& sql);
  Statement prepare(std::string_view sql);
  std::int64_t last_insert_rowid() const;
  int changes() const;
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

class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&&) = delete;
  Statement(const Statement&) = delete;

  // Binding, 1-based like SQLite. Returns *this for chaining.
  Statement& bind(int i, double v);
  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Statement& bind(int i, const std::string& v);
  Statement& bind_blob(int i, const void* data, std::size_t size);
  Statement& bind_null(int i);

  // true while a row is available.
  bool step();
  // Runs a statement that returns no rows, then resets it for reuse.
  void run();
  void reset();

  double column_double(int i) const;
  std::int64_t column_int(int i) const;
  std::string column_text(int i) const;
  std::vector<unsigned char> column_blob(int i) const;
  bool column_is_null(int i) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// BEGIN IMMEDIATE (writes) or BEGIN DEFERRED (a consistent read) on construction; rolls
// back unless commit() was called. On a connection already in a transaction (a
// Database::WriteScope) it is a savepoint of that transaction instead.
class Transaction {
 public:
  enum class Kind { Write, Read };
  explicit Transaction(Connection& c, Kind kind = Kind::Write);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Connection& c_;
  bool savepoint_ = false;
  bool done_ = false;
};

// Copies the whole database of `source` into a new file at `dest_path` (SQLite's online backup:
// a consistent snapshot, including what is still in the source's write-ahead log).
void backup_database(Connection& source, const std::string& dest_path);

// Packs doubles into a little-endian blob and back (for fixed-size vectors such as lines of
// sight and box corners).
std::vector<unsigned char> pack_doubles(const std::vector<double>& v);
std::vector<double> unpack_doubles(const std::vector<unsigned char>& b);

}  // namespace asr::storage
