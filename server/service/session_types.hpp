#pragma once
// What the session service takes and gives: a session's spec (what to search, how, with which
// robot), its state after a step (what the engine knows), the view a reader gets (the state and
// the process around it) and the record the database keeps. Typed: the service knows no JSON;
// the API's codecs read and write these, the database's record included (injected as a
// SessionCodec).
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/search/asr_session.hpp"
#include "robot_adapters/adapter_factory.hpp"
#include "storage/session_store.hpp"

namespace asr::server {

// A session as its creation asked for it, checked. The per-type settings, the robot's
// capabilities and the occupancy grid are filled in when the session is built, from the
// environment and the robot.
struct SessionSpec {
  std::string environment;
  // The categories to search for. Empty in a request: every category with a model, resolved
  // when the session is created (a category learned later does not join it).
  std::vector<std::string> categories;
  search::SessionConfig config;
  robot_adapters::AdapterSpec robot;
};

// The best instance of a category, as a session shows it.
struct BestInstance {
  std::string id;
  double confidence = 0.0;
  geometry::Pose reference_pose;
};
struct CategoryState {
  double confidence = 0.0;
  bool all_found = false;
  bool instance_complete = false;
  std::optional<BestInstance> best;
};
struct MissingObject {
  std::string type;
  std::string id;
  int count = 0;
};
struct VisitedView {
  geometry::Pose pose;
  std::vector<std::string> searched_types;
  std::vector<std::string> found_types;
  double robot_seconds = 0.0;
};

// What a session knows after a step: everything a reader sees of it but the process.
struct SessionState {
  search::State state = search::State::ObjectSearchInit;
  search::Outcome outcome = search::Outcome::None;
  std::string reason;
  bool suspended = false;  // a robot failure stopped it; a run or step tries again
  int steps = 0;
  std::vector<scene::ObjectObservation> found;
  std::vector<MissingObject> missing;
  std::vector<search::RequiredSceneStatus> required;
  std::map<std::string, CategoryState> categories;
  std::vector<VisitedView> views;
  std::size_t predictions = 0;
  search::SessionStatistics statistics;
};
SessionState capture_state(const search::AsrSession& session);

// A session as a reader gets it.
struct SessionView {
  std::string id;
  SessionState state;
  bool running = false;      // a run or step is in progress
  bool interrupted = false;  // a run was in progress when the server last stopped
  std::optional<robot_adapters::PendingCommand> pending;  // a client-driven robot's command
  std::string request;  // the creation request as the client sent it (JSON text)
  bool resumable() const { return state.suspended || interrupted; }
};

// What the database keeps of a session besides its row, its events and its robot's answers;
// rewritten after every step. Its spec rebuilds the session (the steps are replayed); its state
// shows it while it is not in memory.
struct SessionRecord {
  SessionSpec spec;
  std::optional<SessionState> state;  // none for the rows of servers before records
};

// How the service writes sessions down (the API's codecs, docs/DATA_FORMATS.md "Session
// records").
struct SessionCodec {
  // The record as the database keeps it, with its version.
  std::function<std::string(const SessionRecord&)> write_record;
  // The record of a row, whatever version wrote it (older ones migrated); nullopt when the row
  // holds none that can be read.
  std::function<std::optional<SessionRecord>(const storage::SessionRow&)> read_record;
  // Whether a row's record is of the version write_record writes.
  std::function<bool(const storage::SessionRow&)> record_is_current;
  // An event's details as stored with it.
  std::function<std::string(const search::EventDetails&)> write_details;
  // An event as event streams send it.
  std::function<std::string(const storage::SessionEventRow&)> event_text;
};

}  // namespace asr::server
