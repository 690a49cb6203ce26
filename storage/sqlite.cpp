#include "storage/sqlite.hpp"

#include <sqlite3.h>

#include <cstdio>
#include <cstring>

#include "engine/common/error.hpp"

namespace asr::storage {

namespace {
[[noreturn]] void fail(sqlite3* db, int rc, const std::string& context) {
  std::string msg = context + ": " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
  throw StorageError(rc, msg);
}
}  // namespace

SqliteConnection::SqliteConnection(const std::string& path, Mode mode) {
  int flags = SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_URI;
  std::string target = path;
  switch (mode) {
    case Mode::ReadWriteCreate:
      flags |= SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
      break;
    case Mode::ReadOnly:
      flags |= SQLITE_OPEN_READONLY;
      break;
    case Mode::Immutable: {
      // Read a file we do not own (maybe on a read-only mount) without creating -wal/-shm.
      flags |= SQLITE_OPEN_READONLY;
      std::string escaped;
      for (char ch : path) {
        if (ch == '?' || ch == '#' || ch == '%') {
          char buf[4];
          std::snprintf(buf, sizeof buf, "%%%02X", static_cast<unsigned char>(ch));
          escaped += buf;
        } else {
          escaped += ch;
        }
      }
      target = "file:" + escaped + "?immutable=1";
      break;
    }
  }
  int rc = sqlite3_open_v2(target.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg =
        "cannot open database '" + path + "': " + (db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc));
    sqlite3_close(db_);
    db_ = nullptr;
    throw StorageError(rc, msg);
  }
  sqlite3_extended_result_codes(db_, 1);
}

SqliteConnection::~SqliteConnection() {
  sqlite3_close_v2(db_);
}

void SqliteConnection::harden_for_untrusted_file(std::stop_token stop) {
  stop_ = std::move(stop);
  sqlite3_db_config(db_, SQLITE_DBCONFIG_DEFENSIVE, 1, nullptr);
  sqlite3_db_config(db_, SQLITE_DBCONFIG_TRUSTED_SCHEMA, 0, nullptr);
  sqlite3_db_config(db_, SQLITE_DBCONFIG_ENABLE_TRIGGER, 0, nullptr);
  sqlite3_db_config(db_, SQLITE_DBCONFIG_ENABLE_VIEW, 0, nullptr);
  sqlite3_db_config(db_, SQLITE_DBCONFIG_ENABLE_LOAD_EXTENSION, 0, nullptr);
  sqlite3_limit(db_, SQLITE_LIMIT_LENGTH, kUntrustedMaxLength);
  sqlite3_limit(db_, SQLITE_LIMIT_SQL_LENGTH, 100000);
  sqlite3_limit(db_, SQLITE_LIMIT_COLUMN, 100);
  sqlite3_limit(db_, SQLITE_LIMIT_EXPR_DEPTH, 50);
  sqlite3_limit(db_, SQLITE_LIMIT_COMPOUND_SELECT, 4);
  sqlite3_limit(db_, SQLITE_LIMIT_VDBE_OP, 25000);
  sqlite3_limit(db_, SQLITE_LIMIT_FUNCTION_ARG, 8);
  sqlite3_limit(db_, SQLITE_LIMIT_ATTACHED, 0);
  sqlite3_limit(db_, SQLITE_LIMIT_LIKE_PATTERN_LENGTH, 50);
  sqlite3_limit(db_, SQLITE_LIMIT_VARIABLE_NUMBER, 16);
  sqlite3_limit(db_, SQLITE_LIMIT_TRIGGER_DEPTH, 1);
  exec("PRAGMA mmap_size = 0");
  exec("PRAGMA cell_size_check = ON");
  // Every 1000 virtual-machine steps: a statement that runs long (a crafted generated column)
  // ends as soon as the stop is requested, not at its next row.
  sqlite3_progress_handler(
      db_, 1000,
      [](void* self) -> int {
        return static_cast<SqliteConnection*>(self)->stop_.stop_requested() ? 1 : 0;
      },
      this);
}

void SqliteConnection::exec(const std::string& sql) {
  char* err = nullptr;
  int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    throw StorageError(rc, "sql failed: " + msg);
  }
}

namespace {

class SqliteStatement final : public StatementBackend {
 public:
  SqliteStatement(sqlite3* db, std::string_view sql) : db_(db) {
    int rc = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr);
    if (rc != SQLITE_OK) fail(db, rc, "prepare '" + std::string(sql.substr(0, 80)) + "'");
  }
  ~SqliteStatement() override { sqlite3_finalize(stmt_); }
  SqliteStatement(const SqliteStatement&) = delete;
  SqliteStatement& operator=(const SqliteStatement&) = delete;

  void bind_double(int i, double v) override { check(sqlite3_bind_double(stmt_, i, v)); }
  void bind_int(int i, std::int64_t v) override { check(sqlite3_bind_int64(stmt_, i, v)); }
  void bind_text(int i, const std::string& v) override {
    check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  void bind_blob(int i, const void* data, std::size_t size) override {
    check(sqlite3_bind_blob64(stmt_, i, data, size, SQLITE_TRANSIENT));
  }
  void bind_null(int i) override { check(sqlite3_bind_null(stmt_, i)); }

  bool step() override {
    int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(db_, rc, "step");
  }
  void reset() override {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }

  double column_double(int i) const override { return sqlite3_column_double(stmt_, i); }
  std::int64_t column_int(int i) const override { return sqlite3_column_int64(stmt_, i); }
  std::string column_text(int i) const override {
    const unsigned char* t = sqlite3_column_text(stmt_, i);
    if (!t) return {};
    return std::string(reinterpret_cast<const char*>(t),
                       static_cast<std::size_t>(sqlite3_column_bytes(stmt_, i)));
  }
  std::vector<unsigned char> column_blob(int i) const override {
    const void* p = sqlite3_column_blob(stmt_, i);
    const int n = sqlite3_column_bytes(stmt_, i);
    if (!p || n <= 0) return {};
    const auto* b = static_cast<const unsigned char*>(p);
    return std::vector<unsigned char>(b, b + n);
  }
  bool column_is_null(int i) const override { return sqlite3_column_type(stmt_, i) == SQLITE_NULL; }

 private:
  void check(int rc) const {
    if (rc != SQLITE_OK) fail(db_, rc, "bind");
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

}  // namespace

Statement SqliteConnection::prepare(std::string_view sql) {
  return Statement(std::make_unique<SqliteStatement>(db_, sql));
}

int SqliteConnection::changes() const {
  return sqlite3_changes(db_);
}

bool SqliteConnection::in_transaction() const {
  return sqlite3_get_autocommit(db_) == 0;
}

void SqliteConnection::begin(TransactionKind kind) {
  exec(kind == TransactionKind::Write ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED");
}

bool SqliteConnection::table_exists(const std::string& name) {
  auto st = prepare("SELECT 1 FROM sqlite_master WHERE type='table' AND name=?1");
  st.bind(1, name);
  return st.step();
}

std::vector<std::string> SqliteConnection::column_names(const std::string& table) {
  std::string quoted = "\"";
  for (char ch : table) {
    quoted += ch;
    if (ch == '"') quoted += '"';
  }
  quoted += '"';
  auto st = prepare("PRAGMA table_info(" + quoted + ")");
  std::vector<std::string> out;
  while (st.step()) out.push_back(st.column_text(1));
  return out;
}

void backup_database(SqliteConnection& source, const std::string& dest_path) {
  SqliteConnection dest(dest_path);
  sqlite3_backup* b = sqlite3_backup_init(dest.raw(), "main", source.raw(), "main");
  if (!b) fail(dest.raw(), sqlite3_errcode(dest.raw()), "backup to '" + dest_path + "'");
  const int rc = sqlite3_backup_step(b, -1);
  sqlite3_backup_finish(b);
  if (rc != SQLITE_DONE) fail(dest.raw(), rc, "backup to '" + dest_path + "'");
}

}  // namespace asr::storage
