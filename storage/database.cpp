#include "storage/database.hpp"

#include <cctype>
#include <filesystem>
#include <fstream>

#include "engine/common/error.hpp"
#include "storage/postgres.hpp"
#include "storage/sqlite.hpp"

namespace asr::storage {

namespace {

// Version 1: object types, scene categories with demonstrations, ISM models, environments.
constexpr const char* kSchemaV1 = R"SQL(
CREATE TABLE object_types (
  name TEXT PRIMARY KEY,
  lines_of_sight BLOB,            -- packed doubles, 3 per line, object frame; NULL = default
  bounding_box BLOB,              -- packed doubles, 24 (8 corners); NULL = default
  detection_seconds REAL NOT NULL,
  mesh TEXT NOT NULL DEFAULT '',
  rotation_invariant INTEGER NOT NULL DEFAULT 0,
  updated_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now'))
);
CREATE TABLE scene_categories (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  description TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now'))
);
CREATE TABLE demonstrations (
  id INTEGER PRIMARY KEY,
  category_id INTEGER NOT NULL REFERENCES scene_categories(id) ON DELETE CASCADE,
  source TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now'))
);
CREATE INDEX demonstrations_by_category ON demonstrations(category_id);
CREATE TABLE snapshots (
  id INTEGER PRIMARY KEY,
  demonstration_id INTEGER NOT NULL REFERENCES demonstrations(id) ON DELETE CASCADE,
  idx INTEGER NOT NULL,
  UNIQUE (demonstration_id, idx)
);
CREATE TABLE observations (
  id INTEGER PRIMARY KEY,
  snapshot_id INTEGER NOT NULL REFERENCES snapshots(id) ON DELETE CASCADE,
  type TEXT NOT NULL,
  instance_id TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  confidence REAL NOT NULL,
  weight REAL NOT NULL,
  UNIQUE (snapshot_id, type, instance_id)
);
CREATE TABLE ism_models (
  id INTEGER PRIMARY KEY,
  category_id INTEGER NOT NULL UNIQUE REFERENCES scene_categories(id) ON DELETE CASCADE,
  root TEXT NOT NULL,
  source TEXT NOT NULL,           -- 'imported' or 'learned'
  parameters TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now'))
);
CREATE TABLE isms (
  id INTEGER PRIMARY KEY,
  model_id INTEGER NOT NULL REFERENCES ism_models(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  expected_max_weight INTEGER NOT NULL,
  reference_type TEXT,
  reference_id TEXT,
  UNIQUE (model_id, name)
);
CREATE TABLE ism_votes (
  id INTEGER PRIMARY KEY,
  ism_id INTEGER NOT NULL REFERENCES isms(id) ON DELETE CASCADE,
  type TEXT NOT NULL,
  instance_id TEXT NOT NULL,
  radius REAL NOT NULL,
  o2r_dir_w REAL NOT NULL, o2r_dir_x REAL NOT NULL, o2r_dir_y REAL NOT NULL, o2r_dir_z REAL NOT NULL,
  o2r_rot_w REAL NOT NULL, o2r_rot_x REAL NOT NULL, o2r_rot_y REAL NOT NULL, o2r_rot_z REAL NOT NULL,
  r2o_dir_w REAL NOT NULL, r2o_dir_x REAL NOT NULL, r2o_dir_y REAL NOT NULL, r2o_dir_z REAL NOT NULL,
  r2o_rot_w REAL NOT NULL, r2o_rot_x REAL NOT NULL, r2o_rot_y REAL NOT NULL, r2o_rot_z REAL NOT NULL,
  snapshot_index INTEGER NOT NULL
);
CREATE INDEX ism_votes_by_ism ON ism_votes(ism_id);
CREATE TABLE environments (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  grid_resolution REAL,
  grid_origin_x REAL,
  grid_origin_y REAL,
  grid_width INTEGER,
  grid_height INTEGER,
  grid_cells BLOB,                -- int8 per cell, row-major from the origin; NULL = no grid
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now'))
);
CREATE TABLE environment_furniture (
  id INTEGER PRIMARY KEY,
  environment_id INTEGER NOT NULL REFERENCES environments(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  hx REAL NOT NULL, hy REAL NOT NULL, hz REAL NOT NULL
);
CREATE TABLE environment_objects (
  id INTEGER PRIMARY KEY,
  environment_id INTEGER NOT NULL REFERENCES environments(id) ON DELETE CASCADE,
  type TEXT NOT NULL,
  instance_id TEXT NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  mesh TEXT NOT NULL DEFAULT ''
);
)SQL";

// Version 2: ASR sessions (the request they were created with, the steps taken) and their
// append-only events.
constexpr const char* kSchemaV2 = R"SQL(
CREATE TABLE sessions (
  id TEXT PRIMARY KEY,
  request TEXT NOT NULL,
  steps INTEGER NOT NULL DEFAULT 0,
  state TEXT NOT NULL,
  outcome TEXT,
  reason TEXT NOT NULL DEFAULT '',
  summary TEXT NOT NULL DEFAULT '{}',
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')),
  updated_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now'))
);
CREATE TABLE session_events (
  session_id TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
  id INTEGER NOT NULL,
  kind TEXT NOT NULL,
  from_state TEXT NOT NULL,
  to_state TEXT NOT NULL,
  message TEXT NOT NULL,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')),
  PRIMARY KEY (session_id, id)
);
)SQL";

// Version 3: the answers of a session's robot when it is not deterministic (an HTTP bridge, a
// client-driven robot), in order, to rebuild the session from them after a restart.
constexpr const char* kSchemaV3 = R"SQL(
CREATE TABLE session_robot_calls (
  session_id TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
  seq INTEGER NOT NULL,
  kind TEXT NOT NULL,
  payload TEXT NOT NULL,
  PRIMARY KEY (session_id, seq)
);
)SQL";

// Version 4: answers to requests with an Idempotency-Key (a retried POST gets the first answer).
constexpr const char* kSchemaV4 = R"SQL(
CREATE TABLE idempotency_keys (
  route TEXT NOT NULL,
  key TEXT NOT NULL,
  request_hash TEXT NOT NULL,
  status INTEGER NOT NULL,
  content_type TEXT NOT NULL,
  location TEXT NOT NULL DEFAULT '',
  body TEXT NOT NULL,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')),
  PRIMARY KEY (route, key)
);
)SQL";

// Version 5: what a session event shows besides its message (a JSON object for viewers: robot
// configuration, views, found objects, confidences, the prediction cloud, the planned view).
constexpr const char* kSchemaV5 = R"SQL(
ALTER TABLE session_events ADD COLUMN details TEXT NOT NULL DEFAULT '{}';
)SQL";

// Version 6: whether a session was running (a run in progress) when it was last written, so
// that a server that stopped or was killed resumes it at start.
constexpr const char* kSchemaV6 = R"SQL(
ALTER TABLE sessions ADD COLUMN running INTEGER NOT NULL DEFAULT 0;
)SQL";

// Version 7: background jobs (learning a model by topology optimisation): what was asked, how
// far it got and how it ended, so that a job survives a restart (resumed or ended interrupted).
constexpr const char* kSchemaV7 = R"SQL(
CREATE TABLE jobs (
  id TEXT PRIMARY KEY,
  kind TEXT NOT NULL,
  category TEXT NOT NULL,
  state TEXT NOT NULL,
  request TEXT NOT NULL,
  progress TEXT NOT NULL DEFAULT '{}',
  result TEXT NOT NULL DEFAULT '{}',
  error TEXT NOT NULL DEFAULT '',
  attempts INTEGER NOT NULL DEFAULT 0,
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')),
  started_at TEXT NOT NULL DEFAULT '',
  finished_at TEXT NOT NULL DEFAULT '',
  updated_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now'))
);
CREATE INDEX jobs_by_state ON jobs(state, created_at);
)SQL";

// Version 8: which server runs a session (servers sharing one database): the owner's instance
// id and when its lease expires unless renewed, and a cancel another server asked for.
constexpr const char* kSchemaV8 = R"SQL(
ALTER TABLE sessions ADD COLUMN owner TEXT NOT NULL DEFAULT '';
ALTER TABLE sessions ADD COLUMN lease_expires_at TEXT NOT NULL DEFAULT '';
ALTER TABLE sessions ADD COLUMN cancel_requested INTEGER NOT NULL DEFAULT 0;
)SQL";

// Version 9: what servers sharing one database pass to each other besides leases: the command a
// client-driven robot's session waits for (shown by every server), the robot results a client
// sent to a server that does not run the session (relayed to the one that does, which writes
// its answer), and the leases of background jobs.
constexpr const char* kSchemaV9 = R"SQL(
ALTER TABLE sessions ADD COLUMN pending_command TEXT NOT NULL DEFAULT '';
CREATE TABLE session_robot_results (
  session_id TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
  command_id TEXT NOT NULL,
  result TEXT NOT NULL,
  outcome INTEGER NOT NULL DEFAULT -1,
  problem_pointer TEXT NOT NULL DEFAULT '',
  problem TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')),
  PRIMARY KEY (session_id, command_id)
);
ALTER TABLE jobs ADD COLUMN owner TEXT NOT NULL DEFAULT '';
ALTER TABLE jobs ADD COLUMN lease_expires_at TEXT NOT NULL DEFAULT '';
ALTER TABLE jobs ADD COLUMN cancel_requested INTEGER NOT NULL DEFAULT 0;
)SQL";

struct Migration {
  int version;
  const char* sql;
};
constexpr Migration kMigrations[] = {{1, kSchemaV1}, {2, kSchemaV2}, {3, kSchemaV3},
                                     {4, kSchemaV4}, {5, kSchemaV5}, {6, kSchemaV6},
                                     {7, kSchemaV7}, {8, kSchemaV8}, {9, kSchemaV9}};

}  // namespace

void configure_connection(Connection& c) {
  c.exec("PRAGMA busy_timeout = 10000");
  c.exec("PRAGMA foreign_keys = ON");
  c.exec("PRAGMA synchronous = FULL");
}

namespace {

// Replaces the whole word `from` (letters, digits, _ around it do not continue it) by `to`.
std::string replace_word(std::string s, std::string_view from, std::string_view to) {
  auto word = [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_'; };
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at)) {
    const bool starts = at == 0 || !word(s[at - 1]);
    const bool ends = at + from.size() >= s.size() || !word(s[at + from.size()]);
    if (starts && ends) {
      s.replace(at, from.size(), to);
      at += to.size();
    } else {
      at += from.size();
    }
  }
  return s;
}

}  // namespace

std::string postgres_ddl(std::string_view sqlite_ddl) {
  std::string s(sqlite_ddl);
  s = replace_word(s, "INTEGER PRIMARY KEY", "BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY");
  s = replace_word(s, "INTEGER", "BIGINT");
  s = replace_word(s, "REAL", "DOUBLE PRECISION");
  s = replace_word(s, "BLOB", "BYTEA");
  s = replace_word(s, "TEXT", "TEXT COLLATE \"C\"");
  return replace_word(s, "strftime('%Y-%m-%dT%H:%M:%fZ','now')",
                      "to_char(now() AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS.MS\"Z\"')");
}

Database::Database(std::string location)
    : path_(std::move(location)),
      dialect_(is_postgres_url(path_) ? Dialect::Postgres : Dialect::Sqlite) {
  auto c = open_connection();
  if (dialect_ == Dialect::Sqlite) {
    auto& lite = static_cast<SqliteConnection&>(*c);
    // A new database hands the pages of deleted rows back to the disk on reclaim() (the mode
    // can only be chosen before the first table).
    if (!lite.table_exists("schema_version")) c->exec("PRAGMA auto_vacuum = INCREMENTAL");
    // WAL is a property of the file; setting it once per open is cheap and idempotent.
    std::string mode;
    {
      auto st = c->prepare("PRAGMA journal_mode = WAL");
      st.step();
      mode = st.column_text(0);
    }
    if (mode != "wal" && path_ != ":memory:") {
      throw StorageError(0, "cannot switch '" + path_ + "' to WAL mode (got '" + mode + "')");
    }
  }
  migrate(*c);
  idle_.push_back(std::move(c));
}

std::string Database::display_name() const {
  return dialect_ == Dialect::Postgres ? redact_url(path_) : path_;
}

std::uint64_t Database::size_bytes() {
  if (dialect_ == Dialect::Postgres) {
    auto c = acquire();
    auto st = c->prepare("SELECT pg_database_size(current_database())");
    return st.step() ? static_cast<std::uint64_t>(st.column_int(0)) : 0;
  }
  std::error_code ec;
  std::uint64_t bytes = 0;
  for (const char* suffix : {"", "-wal", "-shm"}) {
    const auto size = std::filesystem::file_size(path_ + suffix, ec);
    if (!ec) bytes += size;
  }
  return bytes;
}

std::unique_ptr<Connection> Database::open_connection() {
  if (dialect_ == Dialect::Postgres) return std::make_unique<PostgresConnection>(path_);
  auto c = std::make_unique<SqliteConnection>(path_, SqliteConnection::Mode::ReadWriteCreate);
  configure_connection(*c);
  return c;
}

void Database::migrate(Connection& c) {
  Transaction tx(c);
  c.exec("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)");
  int current = 0;
  {
    auto st = c.prepare("SELECT MAX(version) FROM schema_version");
    if (st.step() && !st.column_is_null(0)) current = static_cast<int>(st.column_int(0));
  }
  if (current > kSchemaVersion) {
    throw StorageError(0, "database '" + display_name() + "' has schema version " +
                              std::to_string(current) + ", newer than this server (" +
                              std::to_string(kSchemaVersion) + ")");
  }
  for (const auto& m : kMigrations) {
    if (m.version <= current) continue;
    c.exec(dialect_ == Dialect::Postgres ? postgres_ddl(m.sql) : std::string(m.sql));
    auto st = c.prepare("INSERT INTO schema_version(version) VALUES (?1)");
    st.bind(1, m.version).run();
  }
  tx.commit();
}

void Database::keep_reserve(std::uint64_t bytes) {
  namespace fs = std::filesystem;
  if (bytes == 0 || path_ == ":memory:" || path_.empty() || dialect_ != Dialect::Sqlite) return;
  const std::string reserve = path_ + ".reserve";
  std::error_code ec;
  if (fs::exists(reserve, ec) && fs::file_size(reserve, ec) >= bytes) return;
  const auto space = fs::space(fs::absolute(path_).parent_path(), ec);
  if (ec || space.available < 3 * bytes) return;  // no room to spare now: none kept
  std::ofstream out(reserve, std::ios::binary | std::ios::trunc);
  const std::string block(1 << 16, '\0');
  for (std::uint64_t written = 0; out && written < bytes; written += block.size())
    out.write(block.data(), static_cast<std::streamsize>(block.size()));
  out.flush();
  if (!out) fs::remove(reserve, ec);
}

bool Database::release_reserve() {
  if (dialect_ != Dialect::Sqlite) return false;
  std::error_code ec;
  return std::filesystem::remove(path_ + ".reserve", ec) && !ec;
}

void Database::reclaim() {
  if (dialect_ != Dialect::Sqlite) return;
  auto c = acquire();
  c->exec("PRAGMA wal_checkpoint(TRUNCATE)");
  c->exec("PRAGMA incremental_vacuum");
}

int Database::schema_version() {
  auto c = acquire();
  auto st = c->prepare("SELECT MAX(version) FROM schema_version");
  st.step();
  return static_cast<int>(st.column_int(0));
}

namespace {
thread_local Database::WriteScope* current_scope = nullptr;
thread_local Database* current_scope_db = nullptr;
}  // namespace

Database::WriteScope::WriteScope(Database& db)
    : db_(db), lease_(db.acquire()), outer_(current_scope) {
  if (outer_ && current_scope_db == &db) {
    lease_->exec("SAVEPOINT asr_scope");
  } else {
    lease_->begin(Connection::TransactionKind::Write);
  }
  current_scope = this;
  current_scope_db = &db;
}

Database::WriteScope::~WriteScope() {
  const bool nested = outer_ && current_scope_db == &db_;
  if (!done_) {
    try {
      lease_->exec(nested ? "ROLLBACK TO SAVEPOINT asr_scope; RELEASE SAVEPOINT asr_scope"
                          : "ROLLBACK");
    } catch (const StorageError&) {
      // Already rolled back by the database (e.g. SQLITE_FULL, a lost connection).
    }
  }
  current_scope = outer_;
  if (!outer_) current_scope_db = nullptr;
}

void Database::WriteScope::commit() {
  const bool nested = outer_ && current_scope_db == &db_;
  lease_->exec(nested ? "RELEASE SAVEPOINT asr_scope" : "COMMIT");
  done_ = true;
}

Database::Lease Database::acquire() {
  if (current_scope && current_scope_db == this) return Lease(*current_scope->lease_);
  {
    std::lock_guard lock(mutex_);
    if (!idle_.empty()) {
      auto c = std::move(idle_.back());
      idle_.pop_back();
      return Lease(this, std::move(c));
    }
  }
  return Lease(this, open_connection());
}

Database::Lease::~Lease() {
  if (!owned_ || !db_ || owned_->broken()) return;
  std::lock_guard lock(db_->mutex_);
  if (db_->idle_.size() < 16) db_->idle_.push_back(std::move(owned_));
}

}  // namespace asr::storage
