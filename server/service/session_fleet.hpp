#pragma once
// Servers that share one database (PostgreSQL) share its sessions: a server runs a session only
// while it holds the session's lease (server/service/leases, LeasedTable::Sessions), renews its
// leases by heartbeat, and takes over a running session whose owner stopped renewing (it resumes
// from the recorded steps, as a restart does); what is a session's own (who runs it, its pending
// command, robot results relayed to its server) is here. On one server's own SQLite file every
// lease is its own: nothing here writes to the database.
#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "server/service/leases.hpp"
#include "storage/database.hpp"
#include "storage/session_store.hpp"

namespace asr::server {

// How the server running a session answered a robot result relayed to it (RelayedRobotResult's
// outcome).
enum class RelayOutcome : int {
  Accepted = 0,         // the result of the pending command
  AlreadyAccepted = 1,  // answered before
  Refused = 2,          // a conflict (not pending, not a client-driven robot): `problem` says
  Invalid = 3,          // a bad field: `problem_pointer`, `problem`
};

class SessionLeases : public Leases {
 public:
  SessionLeases(storage::Database& db, FleetOptions options)
      : Leases(db, storage::LeasedTable::Sessions, std::move(options)) {}

  // The lease of `id` when another server holds it live (who, and the command its robot waits
  // for: one read shows a session another server runs).
  std::optional<storage::SessionLease> held_elsewhere(const std::string& id);
  // The server that holds a live lease of `id` if it is not this one.
  std::optional<std::string> other_owner(const std::string& id);
  // Whether `id` is running (on any server) and will go on: a live lease or one due for takeover.
  bool runs_somewhere(const std::string& id);
  // Client-driven robots (adapter external). The server running `id` publishes the command the
  // session waits for ("" = none) for every server to show (held_elsewhere reads it back).
  void publish_pending(const std::string& id, const std::string& command_json);
  // Relays a client's robot result for `id` to the server running it and waits for that
  // server's answer: nullopt when no answer came (the owner stopped, or gave the run up) and the
  // result was withdrawn. A result accepted before (the same command sent again) is answered at
  // once with AlreadyAccepted; one refused before is relayed again. `wait_for_news(t)` returns
  // when the session's next notification arrives (the owner announces its answer) or after t;
  // it must be armed before the call, so that no notification falls between.
  std::optional<storage::RelayedRobotResult> relay(
      const std::string& id, const std::string& command_id, const std::string& result,
      const std::function<void(std::chrono::milliseconds)>& wait_for_news);
  // Whether the command's result was accepted before (on any server): AlreadyAccepted, or
  // nullopt.
  std::optional<storage::RelayedRobotResult> earlier_answer(const std::string& id,
                                                            const std::string& command_id);
  // The owner's side: results relayed to it, its answer to one (announced to the servers), and
  // its own acceptance of a
  // result sent to it directly (so that the same result sent to another server is known).
  std::vector<storage::RelayedRobotResult> relayed_results(const std::string& id);
  void answer(const std::string& id, const storage::RelayedRobotResult& answer);
  void record_accepted(const std::string& id, const std::string& command_id,
                       const std::string& result);
};

}  // namespace asr::server
