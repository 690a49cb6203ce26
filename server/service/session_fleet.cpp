#include "server/service/session_fleet.hpp"

#include <unistd.h>

#include <random>

#include "storage/session_store.hpp"

namespace asr::server {

SessionLeases::SessionLeases(storage::Database& db, FleetOptions options)
    : db_(db), options_(std::move(options)), shared_(db.dialect() == storage::Dialect::Postgres) {
  if (options_.instance_id.empty()) options_.instance_id = default_instance_id();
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
