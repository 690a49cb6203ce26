#pragma once
// ASR sessions in SQLite: the request a session was created with, how many steps it has taken
// and its outcome, plus its append-only events. A session is rebuilt after a restart by
// replaying its steps (the simulated robot is deterministic for a seed).
#include <optional>
#include <string>
#include <vector>

#include "storage/sqlite.hpp"

namespace asr::storage {

struct SessionRow {
  std::string id;
  std::string request;  // JSON as given
  int steps = 0;
  std::string state;
  std::optional<std::string> outcome;
  std::string reason;
  std::string summary;  // JSON snapshot of the last step (state shown while not loaded)
  std::string created_at;
  std::string updated_at;
};

struct SessionEventRow {
  int id = 0;
  std::string kind, from_state, to_state, message, created_at;
};

void insert_session(Connection& c, const SessionRow& row);
// Updates steps, state, outcome, reason and summary, and appends the events.
void update_session(Connection& c, const SessionRow& row,
                    const std::vector<SessionEventRow>& new_events);
std::optional<SessionRow> get_session(Connection& c, const std::string& id);
std::vector<SessionRow> list_sessions(Connection& c);
bool delete_session(Connection& c, const std::string& id);
std::vector<SessionEventRow> session_events(Connection& c, const std::string& id, int after,
                                            int limit);

}  // namespace asr::storage
