#include "server/service/leases.hpp"

#include <unistd.h>

#include <iostream>
#include <random>

namespace asr::server {

Leases::Leases(storage::Database& db, storage::LeasedTable table, FleetOptions options)
    : db_(db),
      table_(table),
      options_(std::move(options)),
      shared_(db.dialect() == storage::Dialect::Postgres) {
  if (options_.instance_id.empty()) options_.instance_id = default_instance_id();
  if (!shared_) return;
  try {
    release_all();
  } catch (const std::exception& e) {
    std::cerr << "asr-server: cannot give back earlier leases (they expire): " << e.what()
              << std::endl;
  }
}

std::string Leases::expiry() const {
  return storage::utc_now_text(-options_.lease_seconds);
}

bool Leases::claim(const std::string& id) {
  if (!shared_) return true;
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  const bool held =
      storage::claim_lease(*c, table_, id, options_.instance_id, storage::utc_now_text(), expiry());
  tx.commit();
  return held;
}

void Leases::release(const std::string& id) {
  if (!shared_) return;
  auto c = db_.acquire();
  storage::release_lease(*c, table_, id, options_.instance_id);
}

void Leases::release_all() {
  if (!shared_) return;
  auto c = db_.acquire();
  storage::release_leases(*c, table_, options_.instance_id);
}

std::vector<std::string> Leases::renew() {
  if (!shared_) return {};
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  auto held = storage::renew_leases(*c, table_, options_.instance_id, expiry());
  tx.commit();
  return held;
}

std::vector<std::string> Leases::take_orphans(int limit) {
  if (!shared_) return {};
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  const std::string now = storage::utc_now_text();
  std::vector<std::string> taken;
  for (const auto& id : storage::orphaned(*c, table_, now, limit)) {
    if (storage::claim_lease(*c, table_, id, options_.instance_id, now, expiry()))
      taken.push_back(id);
  }
  tx.commit();
  return taken;
}

std::vector<std::string> Leases::cancel_requests() {
  if (!shared_) return {};
  auto c = db_.acquire();
  return storage::cancel_requests(*c, table_, options_.instance_id);
}

void Leases::request_cancel(const std::string& id) {
  auto c = db_.acquire();
  storage::request_cancel(*c, table_, id);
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
