#pragma once
// ASR sessions in SQLite: the request a session was created with, how many steps it has taken
// and its outcome, plus its append-only events and, for robots that are not deterministic, the
// robot's answers. A session is rebuilt after a restart by replaying its steps (against a fresh
// simulator, or against the recorded answers).
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "storage/connection.hpp"

namespace asr::storage {

struct SessionRow {
  std::string id;
  std::string request;  // JSON as given
  int steps = 0;
  std::string state;
  std::optional<std::string> outcome;
  std::string reason;
  // The session's record as of its last step (JSON written by the server): what it shows while
  // it is not in memory, without the models it was built from. "{}" for sessions of older
  // servers.
  std::string summary;
  bool running = false;     // a run was in progress when the row was last written
  std::string environment;  // from the request (read only)
  std::string created_at;
  std::string updated_at;
};

struct SessionEventRow {
  int id = 0;
  std::string kind, from_state, to_state, message, created_at;
  std::string details = "{}";  // JSON text, as the server writes it
};

// One answer of a session's robot (kind and payload as the robot adapters write them).
struct SessionRobotCallRow {
  std::string kind, payload;
};

void insert_session(Connection& c, const SessionRow& row);
// Updates steps, state, outcome, reason, summary and running, and appends the events and robot
// answers
// (`first_call` is the sequence number of the first of `new_calls`).
void update_session(Connection& c, const SessionRow& row,
                    const std::vector<SessionEventRow>& new_events,
                    const std::vector<SessionRobotCallRow>& new_calls = {}, int first_call = 0);
std::vector<SessionRobotCallRow> session_robot_calls(Connection& c, const std::string& id);
std::optional<SessionRow> get_session(Connection& c, const std::string& id);
// Every session without its request and record (id, state, outcome, steps, running, environment,
// times), oldest first.
std::vector<SessionRow> list_sessions(Connection& c);
// The ids of the sessions whose row says a run was in progress, oldest first.
std::vector<std::string> running_session_ids(Connection& c);
void set_session_running(Connection& c, const std::string& id, bool running);
// Replaces the record (`summary`) alone, the session unchanged (a record migrated to a newer
// version): updated_at stays.
void set_session_record(Connection& c, const std::string& id, const std::string& summary);
// How many sessions have each outcome ("" = none yet).
std::map<std::string, int> count_sessions_by_outcome(Connection& c);
bool delete_session(Connection& c, const std::string& id);
int count_sessions(Connection& c);
// Deletes the sessions that ended (an outcome) and were last changed more than `days` ago;
// returns their ids.
std::vector<std::string> delete_sessions_ended_before(Connection& c, double days);
std::vector<SessionEventRow> session_events(Connection& c, const std::string& id, int after,
                                            int limit);

// A session's lease as the servers sharing one database see it (storage/lease_store: taken,
// renewed, given back and taken over there, LeasedTable::Sessions).
struct SessionLease {
  std::string owner;       // "" = none
  std::string expires_at;  // UTC text, as utc_now_text
  bool cancel_requested = false;
  bool running = false;
  bool ended = false;           // it has an outcome
  std::string pending_command;  // as session_pending_command
};
std::optional<SessionLease> session_lease(Connection& c, const std::string& id);
// PostgreSQL: tells every server listening on kSessionChannel that session `id` changed (sent
// when the transaction commits); SQLite: nothing (one server).
constexpr const char* kSessionChannel = "asr_sessions";
void announce_session_change(Connection& c, const std::string& id);

// The command a client-driven robot's session waits for, as JSON text ("" = none), written by
// the server that runs it for the others to show.
void set_session_pending_command(Connection& c, const std::string& id, const std::string& json);
std::string session_pending_command(Connection& c, const std::string& id);

// Robot results relayed between servers: a client's result for a session another server runs,
// stored for that server, which answers it (`outcome` >= 0) for the first to read.
struct RelayedRobotResult {
  std::string command_id;
  std::string result;  // JSON text of the request's `result`
  int outcome = -1;    // -1: not answered yet; otherwise the answering server's code
  std::string problem_pointer, problem;  // why it was refused, if it was
};
// Stores a result unless one for the same command is stored that is not answered yet or was
// accepted (outcome 0 or 1; a refused one is replaced); whether it was stored.
bool relay_robot_result(Connection& c, const std::string& session_id, const std::string& command_id,
                        const std::string& result);
std::optional<RelayedRobotResult> relayed_robot_result(Connection& c, const std::string& session_id,
                                                       const std::string& command_id);
// The results of `session_id` not answered yet, oldest first.
std::vector<RelayedRobotResult> unanswered_robot_results(Connection& c,
                                                         const std::string& session_id);
void answer_robot_result(Connection& c, const std::string& session_id,
                         const RelayedRobotResult& answer);
// Deletes a result not answered yet (its sender gave up waiting); whether it did.
bool withdraw_robot_result(Connection& c, const std::string& session_id,
                           const std::string& command_id);

}  // namespace asr::storage
