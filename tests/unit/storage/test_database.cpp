#include <catch2/catch.hpp>

#include "engine/common/error.hpp"
#include "storage/database.hpp"
#include "tests/support/temp_dir.hpp"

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
    CHECK(c->table_exists(t));
  }
}

TEST_CASE("reopening does not re-run migrations", "[storage]") {
  test::TempDir dir;
  { Database db(dir.file("asr.sqlite")); }
  Database db(dir.file("asr.sqlite"));
  auto c = db.acquire();
  auto st = c->prepare("SELECT COUNT(*) FROM schema_version");
  REQUIRE(st.step());
  CHECK(st.column_int(0) == kSchemaVersion);  // one row per migration
}

TEST_CASE("a database from a newer server is refused", "[storage]") {
  test::TempDir dir;
  {
    Database db(dir.file("asr.sqlite"));
    auto c = db.acquire();
    c->exec("INSERT INTO schema_version(version) VALUES (99)");
  }
  CHECK_THROWS_AS(Database(dir.file("asr.sqlite")), StorageError);
}

TEST_CASE("a transaction that is not committed leaves nothing behind", "[storage]") {
  test::TempDir dir;
  Database db(dir.file("asr.sqlite"));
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
