#include "storage/import/seed.hpp"

#include <filesystem>

#include "engine/common/error.hpp"
#include "storage/database.hpp"
#include "storage/postgres.hpp"
#include "storage/scene_store.hpp"
#include "storage/sqlite.hpp"

namespace asr::storage {

namespace fs = std::filesystem;

namespace {

// Removes `path` and its SQLite side files (-wal, -shm, -journal).
void remove_database_files(const std::string& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(path + suffix, ec);
}

int count_categories(Database& db) {
  auto c = db.acquire();
  return static_cast<int>(list_categories(*c).size());
}

// Every step's paths into `c`, each one's report in `result`.
void import_steps(Connection& c, const std::vector<SeedStep>& steps, SeedResult& result) {
  for (const auto& step : steps) {
    for (const auto& p : step.paths) {
      try {
        result.reports.emplace_back(p, import_path(c, p, step.options));
      } catch (const std::exception& e) {
        throw Error("'" + p + "': " + e.what());
      }
    }
  }
}

// A PostgreSQL database is seeded in one transaction: all of it, or nothing.
SeedResult seed_postgres(const std::string& url, const std::vector<SeedStep>& steps, bool force) {
  SeedResult result;
  Database db(url);
  Database::WriteScope scope(db);
  auto c = db.acquire();
  result.categories_before = static_cast<int>(list_categories(*c).size());
  if (result.categories_before > 0 && !force) return result;
  import_steps(*c, steps, result);
  scope.commit();
  result.outcome = SeedOutcome::Seeded;
  return result;
}

}  // namespace

SeedResult seed_database(const std::string& db_path, const std::vector<SeedStep>& steps,
                         bool force) {
  if (is_postgres_url(db_path)) return seed_postgres(db_path, steps, force);
  SeedResult result;
  const bool existed = fs::exists(db_path);
  const std::string staging = db_path + ".seeding";
  remove_database_files(staging);  // left over from an interrupted run
  if (existed) {
    Database db(db_path);
    result.categories_before = count_categories(db);
    if (result.categories_before > 0 && !force) return result;
    auto c = db.acquire();
    backup_database(static_cast<SqliteConnection&>(*c), staging);
  }  // the last connection closes here: SQLite checkpoints and removes the -wal file
  if (existed && fs::exists(db_path + "-wal")) {
    remove_database_files(staging);
    throw StorageError(0, "'" + db_path + "' is open in another process (a running server?)");
  }
  try {
    {
      Database db(staging);
      auto c = db.acquire();
      import_steps(*c, steps, result);
    }
    fs::rename(staging, db_path);
  } catch (...) {
    remove_database_files(staging);
    throw;
  }
  result.outcome = SeedOutcome::Seeded;
  return result;
}

}  // namespace asr::storage
