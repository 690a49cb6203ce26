#include "server/api/session_record.hpp"

#include "server/api/session_codec.hpp"

namespace asr::server {

namespace {

json parsed(const std::string& text) {
  return json::parse(text, nullptr, false);  // discarded (not an object) when it is not JSON
}

// The version of a record, 0 for none.
int version_of(const json& record) {
  if (!record.is_object()) return 0;
  const auto it = record.find("record_version");
  return it != record.end() && it->is_number_integer() ? it->get<int>() : 0;
}

std::optional<SessionState> read_state(const json& state, const char* suspended_field) {
  try {
    SessionState s = read_session_state(state);
    const auto it = state.find(suspended_field);
    s.suspended = it != state.end() && it->is_boolean() && it->get<bool>();
    return s;
  } catch (const InvalidArgument&) {
    return std::nullopt;  // unreadable: the session is rebuilt from its spec
  }
}

// A spec written before version 3 ran with the defaults of its time: a sim robot that named no
// detector detected exactly, and one detection confirmed a found object. Today's defaults (the
// original's detector, confirmations chosen by the robot) would rebuild another session.
json with_legacy_defaults(json spec) {
  if (!spec.is_object()) return spec;
  auto robot = spec.find("robot");
  if (robot != spec.end() && robot->is_object() && robot->value("adapter", "") == "sim" &&
      !robot->contains("detector"))
    (*robot)["detector"] = {{"preset", "perfect"}};
  if (!spec.contains("confirmations")) spec["confirmations"] = 1;
  return spec;
}

}  // namespace

std::string write_session_record(const SessionRecord& r) {
  json state = r.state ? write_session_state(*r.state) : json(nullptr);
  if (r.state) state["suspended"] = r.state->suspended;
  const json out = {{"record_version", kSessionRecordVersion},
                    {"spec", write_session_spec(r.spec)},
                    {"state", std::move(state)}};
  return out.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::optional<SessionRecord> read_session_record(const storage::SessionRow& row) {
  const json record = parsed(row.summary);
  const int version = version_of(record);
  try {
    if (version == kSessionRecordVersion || version == 2) {
      const json& spec = record.at("spec");
      SessionRecord r{read_session_spec(version == 2 ? with_legacy_defaults(spec) : spec),
                      std::nullopt};
      if (record.contains("state") && record["state"].is_object())
        r.state = read_state(record["state"], "suspended");
      return r;
    }
    // Version 1 (the resource without its process fields, in which `resumable` was
    // `suspended`) and rows without a record: the spec is the request.
    SessionRecord r{read_session_spec(with_legacy_defaults(parsed(row.request))), std::nullopt};
    if (version == 1) r.state = read_state(record, "resumable");
    return r;
  } catch (const InvalidArgument&) {
    return std::nullopt;
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

bool session_record_is_current(const storage::SessionRow& row) {
  return version_of(parsed(row.summary)) == kSessionRecordVersion;
}

SessionCodec session_codec(std::function<std::string(const storage::SessionEventRow&)> event_text) {
  SessionCodec c;
  c.write_record = write_session_record;
  c.read_record = read_session_record;
  c.record_is_current = session_record_is_current;
  c.write_details = [](const search::EventDetails& d) {
    return write_event_details(d).dump(-1, ' ', false, json::error_handler_t::replace);
  };
  c.event_text = std::move(event_text);
  return c;
}

}  // namespace asr::server
