#pragma once
// The project database on each backend for the storage suite: a SQLite file, or a fresh database
// on a throw-away PostgreSQL cluster (scripts/postgres-cluster.sh: initdb into a temp folder as
// an unprivileged user, a free loopback port), started on the first use in a process and
// stopped when it exits.
#include <string>

#include "tests/support/temp_dir.hpp"

namespace asr::test {

enum class Backend { Sqlite, Postgres };
const char* backend_name(Backend b);

// The URL of the shared cluster's `postgres` database; "" (and the reason in `why`) when no
// cluster can be started (no PostgreSQL binaries).
std::string postgres_server_url(std::string* why = nullptr);

// A new, empty database on the shared cluster: its URL (throws when the cluster cannot start).
std::string fresh_postgres_database();

// A fresh project database location on `backend`: a file in `dir`, or a new database on the
// cluster; "" when the backend cannot run here (the reason in `why`).
std::string fresh_database(Backend backend, const TempDir& dir, std::string* why = nullptr);

}  // namespace asr::test

// In a TEST_CASE: the rest of it runs once per backend (a Catch2 generator), with `location`
// naming a fresh database on it and `dir` a temp folder; on a machine without PostgreSQL the
// PostgreSQL run warns and passes.
#define ASR_FOR_EACH_BACKEND(dir, location)                                                        \
  const auto asr_backend = GENERATE(::asr::test::Backend::Sqlite, ::asr::test::Backend::Postgres); \
  ::asr::test::TempDir dir;                                                                        \
  std::string asr_why;                                                                             \
  const std::string location = ::asr::test::fresh_database(asr_backend, dir, &asr_why);            \
  if (location.empty()) {                                                                          \
    WARN("skipped on " << ::asr::test::backend_name(asr_backend) << ": " << asr_why);              \
    return;                                                                                        \
  }                                                                                                \
  INFO("backend: " << ::asr::test::backend_name(asr_backend))

// In a TEST_CASE that needs PostgreSQL: warns and passes on a machine without it.
#define ASR_SKIP_WITHOUT_POSTGRES()                           \
  do {                                                        \
    std::string asr_why;                                      \
    if (::asr::test::postgres_server_url(&asr_why).empty()) { \
      WARN("skipped: " << asr_why);                           \
      return;                                                 \
    }                                                         \
  } while (0)
