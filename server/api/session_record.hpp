#pragma once
// The database's record of a session (docs/DATA_FORMATS.md "Session records"): what the
// session service keeps of a session after every step, apart from its row, events and robot
// answers. Version 2:
//   {"record_version": 2, "spec": <the spec as a creation request, every setting explicit>,
//    "state": <the state as the resource shows it, and "suspended">}
// Version 1 kept the resource without its process fields; its spec is the request column.
// Rows of servers before records ("{}") have only the request: their state is rebuilt.
#include <optional>
#include <string>

#include "server/service/session_types.hpp"
#include "storage/session_store.hpp"

namespace asr::server {

constexpr int kSessionRecordVersion = 3;

std::string write_session_record(const SessionRecord& record);
// The record of a row in any version; nullopt when not even the spec can be read.
std::optional<SessionRecord> read_session_record(const storage::SessionRow& row);
bool session_record_is_current(const storage::SessionRow& row);

// These and the events' details, for the session service; `event_text` is an event as event
// streams send it.
SessionCodec session_codec(std::function<std::string(const storage::SessionEventRow&)> event_text);

}  // namespace asr::server
