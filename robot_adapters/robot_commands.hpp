#pragma once
// Robot commands that a client performs (the `external` adapter): what the session waits for
// and how the client answers. The server reaches a client-driven robot only through this
// interface, never through the concrete adapter.
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/robot/robot_model.hpp"

namespace asr::robot_adapters {

enum class CommandKind { State, Move, Detect };
const char* command_kind_name(CommandKind k);  // "state", "move", "detect"

struct PendingCommand {
  std::string id;
  CommandKind kind = CommandKind::State;
  robot::RobotConfiguration goal;  // Move
  std::vector<std::string> types;  // Detect
};

enum class SubmitOutcome {
  Accepted,         // the result of the pending command
  AlreadyAccepted,  // the same command answered again (idempotent)
  NotPending,       // no such command is waiting
};

class CommandChannel {
 public:
  virtual ~CommandChannel() = default;
  virtual std::optional<PendingCommand> pending() const = 0;
  // `wake` is called (without the channel's lock) whenever a command becomes pending.
  virtual void on_pending(std::function<void()> wake) = 0;
  // `result`: {"state": …} | {"move": …} | {"detect": …} in the robot protocol's JSON, or
  // {"failure": {"kind": "robot_unavailable" | "robot_error", "message": …}}. Throws
  // InvalidArgument naming the bad field (pointers below /result).
  virtual SubmitOutcome submit(const std::string& command_id, const nlohmann::json& result) = 0;
};

// JSON of a pending command (the `pending` field of a session), and back (as another server
// wrote it; throws InvalidArgument).
nlohmann::json write_pending_command(const PendingCommand& c);
PendingCommand read_pending_command(const nlohmann::json& v);

}  // namespace asr::robot_adapters
