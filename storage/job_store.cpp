#include "storage/job_store.hpp"

namespace asr::storage {

namespace {

constexpr const char* kColumns =
    "id, kind, category, state, request, progress, result, error, attempts, created_at, "
    "started_at, finished_at, updated_at, owner";

JobRow read_row(const Statement& st) {
  JobRow r;
  r.id = st.column_text(0);
  r.kind = st.column_text(1);
  r.category = st.column_text(2);
  r.state = st.column_text(3);
  r.request = st.column_text(4);
  r.progress = st.column_text(5);
  r.result = st.column_text(6);
  r.error = st.column_text(7);
  r.attempts = static_cast<int>(st.column_int(8));
  r.created_at = st.column_text(9);
  r.started_at = st.column_text(10);
  r.finished_at = st.column_text(11);
  r.updated_at = st.column_text(12);
  r.owner = st.column_text(13);
  return r;
}

std::vector<JobRow> read_rows(Statement& st) {
  std::vector<JobRow> out;
  while (st.step()) out.push_back(read_row(st));
  return out;
}

}  // namespace

void insert_job(Connection& c, const JobRow& row) {
  auto st = c.prepare(
      "INSERT INTO jobs(id, kind, category, state, request, progress, created_at, owner) VALUES "
      "(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)");
  st.bind(1, row.id)
      .bind(2, row.kind)
      .bind(3, row.category)
      .bind(4, row.state)
      .bind(5, row.request)
      .bind(6, row.progress)
      .bind(7, row.created_at.empty() ? utc_now_text() : row.created_at)
      .bind(8, row.owner)
      .run();
}

namespace {

void write_job(Connection& c, const JobRow& row, const std::string* owner) {
  auto st = c.prepare(
      std::string("UPDATE jobs SET state = ?2, progress = ?3, result = ?4, error = ?5, "
                  "attempts = ?6, started_at = ?7, finished_at = ?8, updated_at = ?9 WHERE "
                  "id = ?1") +
      (owner ? " AND owner = ?10" : ""));
  st.bind(1, row.id)
      .bind(2, row.state)
      .bind(3, row.progress)
      .bind(4, row.result)
      .bind(5, row.error)
      .bind(6, row.attempts)
      .bind(7, row.started_at)
      .bind(8, row.finished_at)
      .bind(9, utc_now_text());
  if (owner) st.bind(10, *owner);
  st.run();
}

}  // namespace

void update_job(Connection& c, const JobRow& row) {
  write_job(c, row, nullptr);
}

bool update_job_if_owner(Connection& c, const JobRow& row, const std::string& owner) {
  write_job(c, row, &owner);
  return c.changes() > 0;
}

std::optional<JobRow> get_job(Connection& c, const std::string& id) {
  auto st = c.prepare(std::string("SELECT ") + kColumns + " FROM jobs WHERE id = ?1");
  st.bind(1, id);
  if (!st.step()) return std::nullopt;
  return read_row(st);
}

std::vector<JobRow> list_jobs(Connection& c, int limit) {
  auto st = c.prepare(std::string("SELECT ") + kColumns +
                      " FROM jobs ORDER BY created_at DESC, id DESC LIMIT ?1");
  st.bind(1, limit);
  return read_rows(st);
}

std::vector<JobRow> unfinished_jobs(Connection& c) {
  auto st = c.prepare(std::string("SELECT ") + kColumns +
                      " FROM jobs WHERE state IN ('queued', 'running') ORDER BY created_at, id");
  return read_rows(st);
}

bool delete_job(Connection& c, const std::string& id) {
  auto st = c.prepare("DELETE FROM jobs WHERE id = ?1");
  st.bind(1, id).run();
  return c.changes() > 0;
}

int prune_jobs(Connection& c, int keep) {
  auto st = c.prepare(
      "DELETE FROM jobs WHERE state NOT IN ('queued', 'running') AND id NOT IN (SELECT id FROM "
      "jobs ORDER BY created_at DESC, id DESC LIMIT ?1)");
  st.bind(1, keep).run();
  return c.changes();
}

}  // namespace asr::storage
