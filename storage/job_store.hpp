#pragma once
// Background jobs in SQLite (learning a model by topology optimisation): what was asked, how far
// it got and how it ended. A job's row is written when it is created, when it starts, now and
// then while it runs (its progress) and when it ends; a server that starts finds the jobs that
// were queued or running when it stopped. Functions run inside the caller's transaction.
#include <optional>
#include <string>
#include <vector>

#include "storage/connection.hpp"

namespace asr::storage {

struct JobRow {
  std::string id;
  std::string kind;      // what the job does ("learn_model")
  std::string category;  // the scene category it works on
  std::string state;     // queued | running | succeeded | failed | cancelled
  std::string request;   // JSON as the server wrote it
  std::string progress = "{}";
  std::string result = "{}";  // the job's answer once it succeeded (JSON)
  std::string error;          // a problem (JSON) once it failed; "" otherwise
  int attempts = 0;           // runs started (a run cut by a restart is started again)
  std::string owner;          // servers sharing a database: the one that runs it ("" = none)
  std::string created_at, started_at, finished_at, updated_at;
};

void insert_job(Connection& c, const JobRow& row);
// Writes state, progress, result, error, attempts and the times of `row` (by id).
void update_job(Connection& c, const JobRow& row);
std::optional<JobRow> get_job(Connection& c, const std::string& id);
// The newest first, at most `limit`.
std::vector<JobRow> list_jobs(Connection& c, int limit);
// The jobs that had not ended (queued or running), oldest first.
std::vector<JobRow> unfinished_jobs(Connection& c);
bool delete_job(Connection& c, const std::string& id);
// Deletes ended jobs beyond the newest `keep`; returns how many.
int prune_jobs(Connection& c, int keep);

// Leases: storage/lease_store (LeasedTable::Jobs).
// Writes `row` as update_job does if `owner` still holds its lease; whether it did.
bool update_job_if_owner(Connection& c, const JobRow& row, const std::string& owner);

}  // namespace asr::storage
