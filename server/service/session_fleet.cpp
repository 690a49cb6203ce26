#include "server/service/session_fleet.hpp"

#include <unistd.h>

#include <chrono>
#include <iostream>
#include <random>
#include <thread>

#include "storage/session_store.hpp"

namespace asr::server {

SessionLeases::SessionLeases(storage::Database& db, FleetOptions options)
    : db_(db), options_(std::move(options)), shared_(db.dialect() == storage::Dialect::Postgres) {
  if (options_.instance_id.empty()) options_.instance_id = default_instance_id();
  if (!shared_) return;
  try {
    auto c = db_.acquire();
    storage::release_session_leases(*c, options_.instance_id);
  } catch (const std::exception& e) {
    std::cerr << "asr-server: cannot give back earlier session leases (they expire): " << e.what()
              << std::endl;
  }
}

std::string SessionLeases::expiry() const {
  return storage::utc_now_text(-options_.lease_seconds);
}

bool SessionLeases::claim(const std::string& id) {
  if (!shared_) return true;
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  const bool held =
      storage::claim_session_lease(*c, id, options_.instance_id, storage::utc_now_text(), expiry());
  tx.commit();
  return held;
}

void SessionLeases::release(const std::string& id) {
  if (!shared_) return;
  auto c = db_.acquire();
  storage::release_session_lease(*c, id, options_.instance_id);
}

std::optional<std::string> SessionLeases::other_owner(const std::string& id) {
  if (!shared_) return std::nullopt;
  auto c = db_.acquire();
  const auto lease = storage::session_lease(*c, id);
  if (!lease || lease->owner.empty() || lease->owner == options_.instance_id ||
      lease->expires_at < storage::utc_now_text())
    return std::nullopt;
  return lease->owner;
}

bool SessionLeases::runs_somewhere(const std::string& id) {
  if (!shared_) return false;
  auto c = db_.acquire();
  const auto lease = storage::session_lease(*c, id);
  return lease && lease->running && !lease->ended;
}

std::vector<std::string> SessionLeases::renew() {
  if (!shared_) return {};
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  auto held = storage::renew_session_leases(*c, options_.instance_id, expiry());
  tx.commit();
  return held;
}

std::vector<std::string> SessionLeases::take_orphans(int limit) {
  if (!shared_) return {};
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  const std::string now = storage::utc_now_text();
  std::vector<std::string> taken;
  for (const auto& id : storage::orphaned_sessions(*c, now, limit)) {
    if (storage::claim_session_lease(*c, id, options_.instance_id, now, expiry()))
      taken.push_back(id);
  }
  tx.commit();
  return taken;
}

std::vector<std::string> SessionLeases::cancel_requests() {
  if (!shared_) return {};
  auto c = db_.acquire();
  return storage::cancel_requests(*c, options_.instance_id);
}

void SessionLeases::request_cancel(const std::string& id) {
  auto c = db_.acquire();
  storage::request_session_cancel(*c, id);
}

void SessionLeases::publish_pending(const std::string& id, const std::string& command_json) {
  if (!shared_) return;
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  storage::set_session_pending_command(*c, id, command_json);
  storage::announce_session_change(*c, id);
  tx.commit();
}

std::string SessionLeases::pending_command(const std::string& id) {
  if (!shared_) return {};
  auto c = db_.acquire();
  return storage::session_pending_command(*c, id);
}

namespace {

constexpr auto kRelayPatience = std::chrono::seconds(30);          // then the sender gives up
constexpr auto kRelayOwnerCheck = std::chrono::milliseconds(500);  // is the owner still there?

}  // namespace

std::optional<storage::RelayedRobotResult> SessionLeases::relay(const std::string& id,
                                                                const std::string& command_id,
                                                                const std::string& result) {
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
  auto pause = std::chrono::milliseconds(2);
  for (;;) {
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::milliseconds(50));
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
  if (!shared_) return std::nullopt;
  auto c = db_.acquire();
  auto earlier = storage::relayed_robot_result(*c, id, command_id);
  if (!earlier || (earlier->outcome != static_cast<int>(RelayOutcome::Accepted) &&
                   earlier->outcome != static_cast<int>(RelayOutcome::AlreadyAccepted)))
    return std::nullopt;
  earlier->outcome = static_cast<int>(RelayOutcome::AlreadyAccepted);
  return earlier;
}

std::vector<storage::RelayedRobotResult> SessionLeases::relayed_results(const std::string& id) {
  if (!shared_) return {};
  auto c = db_.acquire();
  return storage::unanswered_robot_results(*c, id);
}

void SessionLeases::answer(const std::string& id, const storage::RelayedRobotResult& answer) {
  auto c = db_.acquire();
  storage::answer_robot_result(*c, id, answer);
}

void SessionLeases::record_accepted(const std::string& id, const std::string& command_id,
                                    const std::string& result) {
  if (!shared_) return;
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  storage::relay_robot_result(*c, id, command_id, result);
  storage::RelayedRobotResult accepted;
  accepted.command_id = command_id;
  accepted.outcome = static_cast<int>(RelayOutcome::Accepted);
  storage::answer_robot_result(*c, id, accepted);
  tx.commit();
}

std::string default_instance_id() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  std::random_device rd;
  static const char* hex = "0123456789abcdef";
  std::string suffix;
  for (int i = 0; i < 6; ++i) suffix += hex[rd() & 15];
  return std::string(host[0] ? host : "asr") + "-" + std::to_string(::getpid()) + "-" + suffix;
}

}  // namespace asr::server
