#include "server/service/session_fleet.hpp"

#include <chrono>
#include <iostream>

#include "storage/session_store.hpp"

namespace asr::server {

std::optional<storage::SessionLease> SessionLeases::held_elsewhere(const std::string& id) {
  if (!shared()) return std::nullopt;
  auto c = db_.acquire();
  auto lease = storage::session_lease(*c, id);
  if (!lease || lease->owner.empty() || lease->owner == instance_id() ||
      lease->expires_at < storage::utc_now_text())
    return std::nullopt;
  return lease;
}

std::optional<std::string> SessionLeases::other_owner(const std::string& id) {
  if (auto lease = held_elsewhere(id)) return lease->owner;
  return std::nullopt;
}

bool SessionLeases::runs_somewhere(const std::string& id) {
  if (!shared()) return false;
  auto c = db_.acquire();
  const auto lease = storage::session_lease(*c, id);
  return lease && lease->running && !lease->ended;
}

void SessionLeases::publish_pending(const std::string& id, const std::string& command_json) {
  if (!shared()) return;
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  storage::set_session_pending_command(*c, id, command_json);
  storage::announce_session_change(*c, id);
  tx.commit();
}

namespace {

constexpr auto kRelayPatience = std::chrono::seconds(30);          // then the sender gives up
constexpr auto kRelayOwnerCheck = std::chrono::milliseconds(500);  // is the owner still there?
// The answer is announced; a notification lost (a listener reconnecting) costs at most this.
constexpr auto kRelayLook = std::chrono::milliseconds(100);

}  // namespace

std::optional<storage::RelayedRobotResult> SessionLeases::relay(
    const std::string& id, const std::string& command_id, const std::string& result,
    const std::function<void(std::chrono::milliseconds)>& wait_for_news) {
  bool stored = false;
  {
    auto c = db_.acquire();
    storage::Transaction tx(*c);
    stored = storage::relay_robot_result(*c, id, command_id, result);
    if (stored) storage::announce_session_change(*c, id);  // wakes the owner
    tx.commit();
  }
  if (!stored)
    if (auto earlier = earlier_answer(id, command_id)) return earlier;
  const auto start = std::chrono::steady_clock::now();
  auto checked = start;
  for (;;) {
    wait_for_news(kRelayLook);
    {
      auto c = db_.acquire();
      const auto r = storage::relayed_robot_result(*c, id, command_id);
      if (!r) return std::nullopt;  // deleted with its session
      if (r->outcome >= 0) return r;
    }
    const auto now = std::chrono::steady_clock::now();
    const bool give_up = now - start > kRelayPatience;
    if (!give_up && now - checked < kRelayOwnerCheck) continue;
    checked = now;
    if (!give_up && other_owner(id)) continue;
    auto c = db_.acquire();
    if (storage::withdraw_robot_result(*c, id, command_id)) return std::nullopt;
    // Answered meanwhile: read at the next turn.
  }
}

std::optional<storage::RelayedRobotResult> SessionLeases::earlier_answer(
    const std::string& id, const std::string& command_id) {
  if (!shared()) return std::nullopt;
  auto c = db_.acquire();
  auto earlier = storage::relayed_robot_result(*c, id, command_id);
  if (!earlier || (earlier->outcome != static_cast<int>(RelayOutcome::Accepted) &&
                   earlier->outcome != static_cast<int>(RelayOutcome::AlreadyAccepted)))
    return std::nullopt;
  earlier->outcome = static_cast<int>(RelayOutcome::AlreadyAccepted);
  return earlier;
}

std::vector<storage::RelayedRobotResult> SessionLeases::relayed_results(const std::string& id) {
  if (!shared()) return {};
  auto c = db_.acquire();
  return storage::unanswered_robot_results(*c, id);
}

void SessionLeases::answer(const std::string& id, const storage::RelayedRobotResult& answer) {
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  storage::answer_robot_result(*c, id, answer);
  storage::announce_session_change(*c, id);  // wakes the server that relayed it
  tx.commit();
}

void SessionLeases::record_accepted(const std::string& id, const std::string& command_id,
                                    const std::string& result) {
  if (!shared()) return;
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  storage::relay_robot_result(*c, id, command_id, result);
  storage::RelayedRobotResult accepted;
  accepted.command_id = command_id;
  accepted.outcome = static_cast<int>(RelayOutcome::Accepted);
  storage::answer_robot_result(*c, id, accepted);
  tx.commit();
}

}  // namespace asr::server
