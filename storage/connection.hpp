#pragma once
// The project database's connection, whatever stores it: SQLite (the embedded default,
// storage/sqlite.hpp) or PostgreSQL (a fleet, storage/postgres.hpp). The stores write one SQL
// for both: `?N` parameters (1-based), RETURNING for new ids, ON CONFLICT for upserts, times
// bound from C++ (utc_now_text) rather than computed by the database. Every failure becomes
// asr::StorageError with the backend's code and a StorageError::Kind the server answers by.
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace asr::storage {

enum class Dialect { Sqlite, Postgres };

// A statement's backend: bound, stepped row by row, read by column (0-based).
class StatementBackend {
 public:
  virtual ~StatementBackend() = default;
  virtual void bind_double(int i, double v) = 0;
  virtual void bind_int(int i, std::int64_t v) = 0;
  virtual void bind_text(int i, const std::string& v) = 0;
  virtual void bind_blob(int i, const void* data, std::size_t size) = 0;
  virtual void bind_null(int i) = 0;
  virtual bool step() = 0;
  virtual void reset() = 0;
  virtual double column_double(int i) const = 0;
  virtual std::int64_t column_int(int i) const = 0;
  virtual std::string column_text(int i) const = 0;
  virtual std::vector<unsigned char> column_blob(int i) const = 0;
  virtual bool column_is_null(int i) const = 0;
};

class Statement {
 public:
  explicit Statement(std::unique_ptr<StatementBackend> b) : b_(std::move(b)) {}

  // Binding, 1-based like the SQL's ?N. Returns *this for chaining.
  Statement& bind(int i, double v) { return b_->bind_double(i, v), *this; }
  Statement& bind(int i, std::int64_t v) { return b_->bind_int(i, v), *this; }
  Statement& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Statement& bind(int i, const std::string& v) { return b_->bind_text(i, v), *this; }
  Statement& bind_blob(int i, const void* data, std::size_t size) {
    return b_->bind_blob(i, data, size), *this;
  }
  Statement& bind_null(int i) { return b_->bind_null(i), *this; }

  // true while a row is available.
  bool step() { return b_->step(); }
  // Runs a statement that returns no rows, then resets it for reuse.
  void run() {
    step();
    reset();
  }
  // Runs an INSERT … RETURNING id, then resets it: the new row's id.
  std::int64_t insert_returning_id() {
    const bool row = step();
    const std::int64_t id = row ? column_int(0) : 0;
    reset();
    return id;
  }
  // Clears the bindings and the rows: the next step() runs it again.
  void reset() { b_->reset(); }

  double column_double(int i) const { return b_->column_double(i); }
  std::int64_t column_int(int i) const { return b_->column_int(i); }
  std::string column_text(int i) const { return b_->column_text(i); }
  std::vector<unsigned char> column_blob(int i) const { return b_->column_blob(i); }
  bool column_is_null(int i) const { return b_->column_is_null(i); }

 private:
  std::unique_ptr<StatementBackend> b_;
};

class Connection {
 public:
  enum class TransactionKind { Write, Read };
  virtual ~Connection() = default;
  virtual Dialect dialect() const = 0;
  // Runs one or more statements without parameters or rows.
  virtual void exec(const std::string& sql) = 0;
  virtual Statement prepare(std::string_view sql) = 0;
  // Rows changed by the last INSERT, UPDATE or DELETE that ran to its end.
  virtual int changes() const = 0;
  virtual bool in_transaction() const = 0;
  // Starts a transaction. Writes are serialised database-wide (SQLite's BEGIN IMMEDIATE; on
  // PostgreSQL one advisory lock), so a check and the write it guards see no other writer;
  // reads see one snapshot.
  virtual void begin(TransactionKind kind) = 0;
  // A connection that lost its server: not returned to a pool.
  virtual bool broken() const { return false; }
};

// BEGIN (Connection::begin) on construction; rolls back unless commit() was called. On a
// connection already in a transaction (a Database::WriteScope) it is a savepoint of that
// transaction instead.
class Transaction {
 public:
  using Kind = Connection::TransactionKind;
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

// Now in UTC as the stores write times: 2026-12-24T03:15:42.123Z (sorts as text);
// `minus_seconds` earlier.
std::string utc_now_text(double minus_seconds = 0.0);

// Packs doubles into a little-endian blob and back (for fixed-size vectors such as lines of
// sight and box corners).
std::vector<unsigned char> pack_doubles(const std::vector<double>& v);
std::vector<double> unpack_doubles(const std::vector<unsigned char>& b);

}  // namespace asr::storage
