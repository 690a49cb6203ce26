#include "storage/session_store.hpp"

namespace asr::storage {

namespace {
// The session's environment, from the request it was created with.
std::string environment_column(const Connection& c) {
  return c.dialect() == Dialect::Postgres ? "coalesce(request::jsonb ->> 'environment', '')"
                                          : "coalesce(json_extract(request, '$.environment'), '')";
}
std::string columns(const Connection& c) {
  return "id, request, steps, state, outcome, reason, summary, created_at, updated_at, running, " +
         environment_column(c);
}
SessionRow read_row(const Statement& st) {
  SessionRow r;
  r.id = st.column_text(0);
  r.request = st.column_text(1);
  r.steps = static_cast<int>(st.column_int(2));
  r.state = st.column_text(3);
  if (!st.column_is_null(4)) r.outcome = st.column_text(4);
  r.reason = st.column_text(5);
  r.summary = st.column_text(6);
  r.created_at = st.column_text(7);
  r.updated_at = st.column_text(8);
  r.running = st.column_int(9) != 0;
  r.environment = st.column_text(10);
  return r;
}
}  // namespace

void insert_session(Connection& c, const SessionRow& row) {
  auto st = c.prepare(
      "INSERT INTO sessions(id, request, steps, state, summary) VALUES (?1, ?2, ?3, ?4, ?5)");
  st.bind(1, row.id)
      .bind(2, row.request)
      .bind(3, row.steps)
      .bind(4, row.state)
      .bind(5, row.summary)
      .run();
}

void update_session(Connection& c, const SessionRow& row,
                    const std::vector<SessionEventRow>& events,
                    const std::vector<SessionRobotCallRow>& calls, int first_call) {
  auto st = c.prepare(
      "UPDATE sessions SET steps = ?2, state = ?3, outcome = ?4, reason = ?5, summary = ?6, "
      "running = ?7, updated_at = ?8 WHERE id = ?1");
  st.bind(1, row.id).bind(2, row.steps).bind(3, row.state);
  if (row.outcome) {
    st.bind(4, *row.outcome);
  } else {
    st.bind_null(4);
  }
  const std::string now = utc_now_text();
  st.bind(5, row.reason).bind(6, row.summary).bind(7, row.running ? 1 : 0).bind(8, now).run();
  auto ev = c.prepare(
      "INSERT INTO session_events(session_id, id, kind, from_state, to_state, message, "
      "details, created_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8) ON CONFLICT DO NOTHING");
  for (const auto& e : events) {
    ev.bind(1, row.id)
        .bind(2, e.id)
        .bind(3, e.kind)
        .bind(4, e.from_state)
        .bind(5, e.to_state)
        .bind(6, e.message)
        .bind(7, e.details)
        .bind(8, e.created_at.empty() ? now : e.created_at)
        .run();
  }
  auto rc = c.prepare(
      "INSERT INTO session_robot_calls(session_id, seq, kind, payload) VALUES (?1, ?2, ?3, ?4)");
  for (std::size_t i = 0; i < calls.size(); ++i) {
    rc.bind(1, row.id)
        .bind(2, first_call + static_cast<int>(i))
        .bind(3, calls[i].kind)
        .bind(4, calls[i].payload)
        .run();
  }
}

std::vector<SessionRobotCallRow> session_robot_calls(Connection& c, const std::string& id) {
  auto st =
      c.prepare("SELECT kind, payload FROM session_robot_calls WHERE session_id = ?1 ORDER BY seq");
  st.bind(1, id);
  std::vector<SessionRobotCallRow> out;
  while (st.step()) out.push_back({st.column_text(0), st.column_text(1)});
  return out;
}

std::optional<SessionRow> get_session(Connection& c, const std::string& id) {
  auto st = c.prepare("SELECT " + columns(c) + " FROM sessions WHERE id = ?1");
  st.bind(1, id);
  if (!st.step()) return std::nullopt;
  return read_row(st);
}

std::vector<SessionRow> list_sessions(Connection& c) {
  auto st = c.prepare(
      "SELECT id, '', steps, state, outcome, reason, '', created_at, updated_at, running, " +
      environment_column(c) + " FROM sessions ORDER BY created_at, id");
  std::vector<SessionRow> out;
  while (st.step()) out.push_back(read_row(st));
  return out;
}

std::vector<std::string> running_session_ids(Connection& c) {
  auto st = c.prepare("SELECT id FROM sessions WHERE running = 1 ORDER BY updated_at, id");
  std::vector<std::string> out;
  while (st.step()) out.push_back(st.column_text(0));
  return out;
}

void set_session_running(Connection& c, const std::string& id, bool running) {
  auto st = c.prepare("UPDATE sessions SET running = ?2 WHERE id = ?1");
  st.bind(1, id).bind(2, running ? 1 : 0).run();
}

void set_session_record(Connection& c, const std::string& id, const std::string& summary) {
  auto st = c.prepare("UPDATE sessions SET summary = ?2 WHERE id = ?1");
  st.bind(1, id).bind(2, summary).run();
}

std::map<std::string, int> count_sessions_by_outcome(Connection& c) {
  auto st = c.prepare("SELECT coalesce(outcome, ''), COUNT(*) FROM sessions GROUP BY 1");
  std::map<std::string, int> out;
  while (st.step()) out[st.column_text(0)] = static_cast<int>(st.column_int(1));
  return out;
}

int count_sessions(Connection& c) {
  auto st = c.prepare("SELECT COUNT(*) FROM sessions");
  st.step();
  return static_cast<int>(st.column_int(0));
}

std::vector<std::string> delete_sessions_ended_before(Connection& c, double days) {
  auto st =
      c.prepare("DELETE FROM sessions WHERE outcome IS NOT NULL AND updated_at < ?1 RETURNING id");
  st.bind(1, utc_now_text(days * 86400.0));
  std::vector<std::string> ids;
  while (st.step()) ids.push_back(st.column_text(0));
  return ids;
}

bool delete_session(Connection& c, const std::string& id) {
  auto st = c.prepare("DELETE FROM sessions WHERE id = ?1");
  st.bind(1, id).run();
  return c.changes() > 0;
}

std::vector<SessionEventRow> session_events(Connection& c, const std::string& id, int after,
                                            int limit) {
  auto st = c.prepare(
      "SELECT id, kind, from_state, to_state, message, created_at, details FROM session_events "
      "WHERE session_id = ?1 AND id > ?2 ORDER BY id LIMIT ?3");
  st.bind(1, id).bind(2, after).bind(3, limit);
  std::vector<SessionEventRow> out;
  while (st.step()) {
    SessionEventRow e;
    e.id = static_cast<int>(st.column_int(0));
    e.kind = st.column_text(1);
    e.from_state = st.column_text(2);
    e.to_state = st.column_text(3);
    e.message = st.column_text(4);
    e.created_at = st.column_text(5);
    e.details = st.column_text(6);
    out.push_back(std::move(e));
  }
  return out;
}

std::optional<SessionLease> session_lease(Connection& c, const std::string& id) {
  auto st = c.prepare(
      "SELECT owner, lease_expires_at, cancel_requested, running, "
      "CASE WHEN outcome IS NULL THEN 0 ELSE 1 END, pending_command FROM sessions WHERE id = ?1");
  st.bind(1, id);
  if (!st.step()) return std::nullopt;
  return SessionLease{st.column_text(0),     st.column_text(1),     st.column_int(2) != 0,
                      st.column_int(3) != 0, st.column_int(4) != 0, st.column_text(5)};
}

void announce_session_change(Connection& c, const std::string& id) {
  if (c.dialect() != Dialect::Postgres) return;
  auto st = c.prepare(std::string("SELECT pg_notify('") + kSessionChannel + "', ?1)");
  st.bind(1, id).run();
}

void set_session_pending_command(Connection& c, const std::string& id, const std::string& json) {
  auto st = c.prepare("UPDATE sessions SET pending_command = ?2 WHERE id = ?1");
  st.bind(1, id).bind(2, json).run();
}

std::string session_pending_command(Connection& c, const std::string& id) {
  auto st = c.prepare("SELECT pending_command FROM sessions WHERE id = ?1");
  st.bind(1, id);
  return st.step() ? st.column_text(0) : std::string();
}

bool relay_robot_result(Connection& c, const std::string& session_id, const std::string& command_id,
                        const std::string& result) {
  auto st = c.prepare(
      "INSERT INTO session_robot_results(session_id, command_id, result, created_at) "
      "VALUES (?1, ?2, ?3, ?4) ON CONFLICT (session_id, command_id) DO UPDATE SET "
      "result = excluded.result, outcome = -1, problem_pointer = '', problem = '', "
      "created_at = excluded.created_at WHERE session_robot_results.outcome > 1");
  st.bind(1, session_id).bind(2, command_id).bind(3, result).bind(4, utc_now_text()).run();
  return c.changes() > 0;
}

namespace {

RelayedRobotResult read_relayed(Statement& st) {
  return {st.column_text(0), st.column_text(1), static_cast<int>(st.column_int(2)),
          st.column_text(3), st.column_text(4)};
}

constexpr const char* kRelayedColumns =
    "SELECT command_id, result, outcome, problem_pointer, problem FROM session_robot_results ";

}  // namespace

std::optional<RelayedRobotResult> relayed_robot_result(Connection& c, const std::string& session_id,
                                                       const std::string& command_id) {
  auto st = c.prepare(std::string(kRelayedColumns) + "WHERE session_id = ?1 AND command_id = ?2");
  st.bind(1, session_id).bind(2, command_id);
  if (!st.step()) return std::nullopt;
  return read_relayed(st);
}

std::vector<RelayedRobotResult> unanswered_robot_results(Connection& c,
                                                         const std::string& session_id) {
  auto st = c.prepare(std::string(kRelayedColumns) +
                      "WHERE session_id = ?1 AND outcome < 0 ORDER BY created_at, command_id");
  st.bind(1, session_id);
  std::vector<RelayedRobotResult> out;
  while (st.step()) out.push_back(read_relayed(st));
  return out;
}

void answer_robot_result(Connection& c, const std::string& session_id,
                         const RelayedRobotResult& answer) {
  auto st = c.prepare(
      "UPDATE session_robot_results SET outcome = ?3, problem_pointer = ?4, problem = ?5 "
      "WHERE session_id = ?1 AND command_id = ?2 AND outcome < 0");
  st.bind(1, session_id)
      .bind(2, answer.command_id)
      .bind(3, answer.outcome)
      .bind(4, answer.problem_pointer)
      .bind(5, answer.problem)
      .run();
}

bool withdraw_robot_result(Connection& c, const std::string& session_id,
                           const std::string& command_id) {
  auto st = c.prepare(
      "DELETE FROM session_robot_results WHERE session_id = ?1 AND command_id = ?2 AND "
      "outcome < 0");
  st.bind(1, session_id).bind(2, command_id).run();
  return c.changes() > 0;
}

}  // namespace asr::storage
