#pragma once
// JSON of ASR sessions: the creation request (search settings and the robot), the session
// resource, its events and its pending robot command. The database's record of a session is
// written by session_record.hpp from the same pieces.
#include <optional>
#include <string>
#include <vector>

#include "engine/search/asr_session.hpp"
#include "robot_adapters/adapter_factory.hpp"
#include "server/http/json_io.hpp"
#include "server/service/session_types.hpp"
#include "storage/session_store.hpp"

namespace asr::server {

// A creation request, checked: unknown fields, environment, categories, robot and settings.
SessionSpec read_session_spec(const json& request);
// The spec as a request that reads back to it, every setting explicit (the session record keeps
// it; read_session_spec(write_session_spec(s)) == s).
json write_session_spec(const SessionSpec& spec);
// The fields of a creation request other than environment, categories and robot.
search::SessionConfig read_session_config(const json& request);
// The `robot` object: adapter and its settings (pointers under /robot).
robot_adapters::AdapterSpec read_robot_spec(const json& robot);

// What a session knows (state, outcome, found objects, scenes, views, statistics) as the
// resource and the record both show it, and read back from a record.
json write_session_state(const SessionState& s);
SessionState read_session_state(const json& v);
// The session resource: the state and the process around it.
json write_session(const SessionView& v);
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
