#pragma once
// Seeding a database with a set of import files (the demo data of `make run` and of the Docker
// image's first start). The decision is made by what the database holds, not by whether its file
// exists: a database without scene categories is seeded, one with categories is left alone.
// Seeding is all or nothing: the imports run on a copy beside the database, which replaces it
// only when every import succeeded.
#include <string>
#include <utility>
#include <vector>

#include "storage/import/importers.hpp"

namespace asr::storage {

// One import of a seed: files imported with the same options.
struct SeedStep {
  ImportOptions options;
  std::vector<std::string> paths;  // files or objects/ folders
};

enum class SeedOutcome { Seeded, AlreadySeeded };

struct SeedResult {
  SeedOutcome outcome = SeedOutcome::AlreadySeeded;
  int categories_before = 0;                                  // scene categories the database held
  std::vector<std::pair<std::string, ImportReport>> reports;  // per imported path
};

// Seeds the database at `db_path` (created if missing) unless it already holds scene categories
// and `force` is false. On any failure the database is left as it was (a missing one is not
// created) and the error is rethrown. Not for a database a running server has open: that is
// refused (StorageError) when its write-ahead log is present.
SeedResult seed_database(const std::string& db_path, const std::vector<SeedStep>& steps,
                         bool force);

}  // namespace asr::storage
