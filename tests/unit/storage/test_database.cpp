#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <set>
#include <thread>
#include "engine/common/error.hpp"

#include "storage/database.hpp"
#include "storage/postgres.hpp"
#include "storage/sqlite.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/test_database.hpp"

using namespace asr;
using namespace asr::storage;

namespace {
std::string pragma(Connection& c, const std::string& name) {
  auto st = c.prepare("PRAGMA " + name);
  REQUIRE(st.step());
  return st.column_text(0);
}
}  // namespace

TEST_CASE("a new database is in WAL mode with the schema at the current version", "[storage]") {
  test::TempDir dir;
  Database db(dir.file("asr.sqlite"));
  CHECK(db.schema_version() == kSchemaVersion);
  auto c = db.acquire();
  CHECK(pragma(*c, "journal_mode") == "wal");
  CHECK(pragma(*c, "foreign_keys") == "1");
  CHECK(pragma(*c, "synchronous") == "2");  // FULL
  CHECK(std::stoi(pragma(*c, "busy_timeout")) >= 1000);
  for (const char* t : {"object_types", "scene_categories", "demonstrations", "snapshots",
                        "observations", "ism_models", "isms", "ism_votes", "environments"}) {
    CHECK(static_cast<SqliteConnection&>(*c).table_exists(t));
  }
}

TEST_CASE("reopening does not re-run migrations", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  { Database db(location); }
  Database db(location);
  auto c = db.acquire();
  auto st = c->prepare("SELECT COUNT(*) FROM schema_version");
  REQUIRE(st.step());
  CHECK(st.column_int(0) == kSchemaVersion);  // one row per migration
}

TEST_CASE("a database from a newer server is refused", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  {
    Database db(location);
    auto c = db.acquire();
    c->exec("INSERT INTO schema_version(version) VALUES (99)");
  }
  CHECK_THROWS_AS(Database(location), StorageError);
}

TEST_CASE("a transaction that is not committed leaves nothing behind", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  {
    Transaction tx(*c);
    c->exec("INSERT INTO scene_categories(name) VALUES ('a')");
  }
  auto st = c->prepare("SELECT COUNT(*) FROM scene_categories");
  REQUIRE(st.step());
  CHECK(st.column_int(0) == 0);
}

TEST_CASE("a file that is not SQLite cannot be opened as the database", "[storage]") {
  test::TempDir dir;
  {
    FILE* f = std::fopen(dir.file("junk.sqlite").c_str(), "wb");
    std::fputs("this is not a database at all, just some text that is long enough", f);
    std::fclose(f);
  }
  CHECK_THROWS_AS(Database(dir.file("junk.sqlite")), StorageError);
}

namespace {
// The tables of the schema and their columns, as the database itself lists them.
std::set<std::string> schema_columns(Connection& c) {
  auto st = c.prepare(
      c.dialect() == Dialect::Sqlite
          ? "SELECT m.name || '.' || p.name FROM sqlite_master m, pragma_table_info(m.name) p "
            "WHERE m.type = 'table'"
          : "SELECT table_name || '.' || column_name FROM information_schema.columns "
            "WHERE table_schema = 'public'");
  std::set<std::string> out;
  while (st.step()) out.insert(st.column_text(0));
  return out;
}
}  // namespace

TEST_CASE("both backends have the same schema, table for table and column for column",
          "[storage]") {
  test::TempDir dir;
  std::string why;
  const std::string url = test::fresh_database(test::Backend::Postgres, dir, &why);
  if (url.empty()) {
    WARN("skipped: " << why);
    return;
  }
  Database lite(dir.file("asr.sqlite")), pg(url);
  auto a = lite.acquire();
  auto b = pg.acquire();
  const auto columns = schema_columns(*a);
  CHECK(columns.size() > 100);
  CHECK(columns.count("sessions.running") == 1);
  CHECK(columns == schema_columns(*b));
  CHECK(pg.schema_version() == lite.schema_version());
}

TEST_CASE("values come back exactly as they were written on both backends", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  // (-0.0 is not among them: SQLite stores it as the integer 0.)
  const std::vector<double> doubles = {0.1,
                                       1.0 / 3.0,
                                       std::nextafter(1.0, 2.0),
                                       std::numeric_limits<double>::denorm_min(),
                                       std::numeric_limits<double>::max(),
                                       -123456.789e-300};
  const std::string text = "Teller \xc3\xa4 \xe2\x82\xac 'quoted' \"double\" ?1 $1 \\";
  std::vector<unsigned char> blob = {0, 1, 0, 255, 92, 120, 39};
  Transaction tx(*c);
  auto ins = c->prepare(
      "INSERT INTO environment_furniture(environment_id, name, px, py, pz, qw, qx, qy, qz, hx, "
      "hy, hz) VALUES (?1, ?2, ?3, ?3, ?3, ?3, ?3, ?3, ?3, ?3, ?3, ?3)");
  auto env = c->prepare(
      "INSERT INTO environments(name, grid_cells, grid_width) VALUES (?1, ?2, ?3) RETURNING id");
  env.bind(1, text).bind_blob(2, blob.data(), blob.size()).bind(3, std::int64_t{1} << 40);
  const std::int64_t id = env.insert_returning_id();
  CHECK(id > 0);
  for (double d : doubles) ins.bind(1, id).bind(2, text).bind(3, d).run();
  tx.commit();
  auto st = c->prepare("SELECT px, name FROM environment_furniture ORDER BY id");
  std::vector<double> back;
  while (st.step()) {
    back.push_back(st.column_double(0));
    CHECK(st.column_text(1) == text);
  }
  REQUIRE(back.size() == doubles.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    CHECK(back[i] == doubles[i]);
  }
  auto e = c->prepare("SELECT grid_cells, grid_width, grid_resolution FROM environments");
  REQUIRE(e.step());
  CHECK(e.column_blob(0) == blob);
  CHECK(e.column_int(1) == (std::int64_t{1} << 40));
  CHECK(e.column_is_null(2));
  CHECK_FALSE(e.column_is_null(0));
}

TEST_CASE("text sorts by bytes on both backends", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  std::vector<std::string> names = {"b", "B", "a b", "a", "ab", "_x", "\xc3\xa4", "A"};
  for (const auto& n : names) {
    auto st = c->prepare("INSERT INTO scene_categories(name) VALUES (?1)");
    st.bind(1, n).run();
  }
  auto st = c->prepare("SELECT name FROM scene_categories ORDER BY name");
  std::vector<std::string> back;
  while (st.step()) back.push_back(st.column_text(0));
  std::sort(names.begin(), names.end());
  CHECK(back == names);
}

TEST_CASE("write transactions on two connections are serialised on both backends", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  // Each writer reads the count and writes count + 1 in one transaction: without serialised
  // writers two of them read the same count and a value repeats (or the UNIQUE name fails).
  auto writer = [&] {
    for (int i = 0; i < 20; ++i) {
      auto c = db.acquire();
      Transaction tx(*c);
      auto n = c->prepare("SELECT COUNT(*) FROM scene_categories");
      REQUIRE(n.step());
      const std::int64_t count = n.column_int(0);
      auto ins = c->prepare("INSERT INTO scene_categories(name) VALUES (?1)");
      ins.bind(1, "c" + std::to_string(count)).run();
      tx.commit();
    }
  };
  std::thread a(writer), b(writer);
  a.join();
  b.join();
  auto c = db.acquire();
  auto st = c->prepare("SELECT COUNT(*) FROM scene_categories");
  REQUIRE(st.step());
  CHECK(st.column_int(0) == 40);
}

TEST_CASE("the stores' parameters become PostgreSQL's outside quotes only", "[storage]") {
  CHECK(postgres_parameters("SELECT a FROM t WHERE x = ?1 AND y = ?12") ==
        "SELECT a FROM t WHERE x = $1 AND y = $12");
  CHECK(postgres_parameters("SELECT '?1', \"?2\", 'it''s ?3', ?4") ==
        "SELECT '?1', \"?2\", 'it''s ?3', $4");
  CHECK(postgres_parameters("SELECT ? , ?x") == "SELECT ? , ?x");
  CHECK(redact_url("postgresql://asr:secret@db:5432/asr") == "postgresql://asr:***@db:5432/asr");
  CHECK(redact_url("postgresql://asr@db/asr") == "postgresql://asr@db/asr");
  CHECK(is_postgres_url("postgres://h/db"));
  CHECK_FALSE(is_postgres_url("asr.sqlite"));
}

TEST_CASE(
    "a PostgreSQL server that cannot be reached is a storage error naming it, without its "
    "password",
    "[storage]") {
  try {
    Database db("postgresql://asr:hunter2@127.0.0.1:1/nothing?connect_timeout=2");
    FAIL("connected to nothing");
  } catch (const StorageError& e) {
    const std::string what = e.what();
    CHECK(what.find("127.0.0.1") != std::string::npos);
    CHECK(what.find("hunter2") == std::string::npos);
    CHECK(e.kind() == StorageError::Kind::Busy);
  }
}
