#pragma once
// JSON of ASR sessions: the creation request (search settings and the robot) and the session
// resource, its events and its pending robot command.
#include <optional>
#include <string>
#include <vector>

#include "engine/search/asr_session.hpp"
#include "robot_adapters/adapter_factory.hpp"
#include "server/http/json_io.hpp"
#include "storage/session_store.hpp"

namespace asr::server {

// The fields of a creation request other than environment, categories and robot.
search::SessionConfig read_session_config(const json& request);
// The `robot` object: adapter and its settings (pointers under /robot).
robot_adapters::AdapterSpec read_robot_spec(const json& robot);

// What the resource shows besides the engine's state.
struct SessionView {
  const std::string& id;
  const search::AsrSession& session;
  const json& request;
  bool running = false;
  std::optional<robot_adapters::PendingCommand> pending;
};
json write_session(const SessionView& v);
// What a session stores of its resource after every step (storage::SessionRow::summary): all
// but the fields that describe the process (id, request, running, interrupted, pending), with a
// version. The resource of a session that is not in memory is made from it and its row.
constexpr int kSessionRecordVersion = 1;
json session_record(const json& resource);
// nullopt when the row holds no record (written by an older server).
std::optional<json> session_from_record(const storage::SessionRow& row);
json write_session_events(const std::vector<storage::SessionEventRow>& rows);
// One event as JSON text, the same object write_session_events makes, built around the stored
// details text instead of parsing and writing it again (event streams send many of them).
std::string write_session_event_text(const storage::SessionEventRow& row);
// An event's details as stored with it (docs/API.md "Session events"): only the fields that apply.
// The prediction cloud is compact: types once, then [type index, x, y, z, active-line mask] per
// prediction and its lines of sight as directions.
json write_event_details(const search::EventDetails& d);
json write_session_row(const storage::SessionRow& row);  // an entry of the list

}  // namespace asr::server
