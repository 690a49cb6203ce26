#pragma once
// The leases of one table of leased work (storage/lease_store: sessions, jobs) as one server
// holds them when servers share a database (PostgreSQL): it takes a row's lease before it runs
// it, renews its leases by heartbeat, gives them back when it stops, and takes over the rows in
// progress whose server stopped renewing. On one server's own SQLite file every lease is its
// own: nothing here writes to the database.
#include <string>
#include <vector>

#include "storage/database.hpp"
#include "storage/lease_store.hpp"

namespace asr::server {

struct FleetOptions {
  std::string instance_id;    // this server's name in the leases (serve --instance-id)
  double lease_seconds = 10;  // a lease not renewed for this long may be taken over
};

class Leases {
 public:
  // Shared: gives back the leases a former run of this server (the same instance id) held, so
  // that their rows are taken over. An empty instance id becomes default_instance_id().
  Leases(storage::Database& db, storage::LeasedTable table, FleetOptions options);

  // Whether other servers may share the database (PostgreSQL): only then are leases kept.
  bool shared() const { return shared_; }
  const std::string& instance_id() const { return options_.instance_id; }
  double lease_seconds() const { return options_.lease_seconds; }
  // When a lease taken or renewed now expires (UTC text).
  std::string expiry() const;

  // Takes or renews the lease of `id`; false when another server holds a lease that has not
  // expired. Always true when not shared.
  bool claim(const std::string& id);
  void release(const std::string& id);
  // Gives back every lease of this server (it stops: another server takes its rows at once).
  void release_all();
  // Renews this server's leases; the ids it still holds.
  std::vector<std::string> renew();
  // Rows in progress whose lease expired, now claimed for this server (at most `limit`).
  std::vector<std::string> take_orphans(int limit);
  // This server's rows another server asked to cancel.
  std::vector<std::string> cancel_requests();
  // Asks the owner of `id` to cancel it (it does so at its next heartbeat).
  void request_cancel(const std::string& id);

 protected:
  storage::Database& db_;

 private:
  storage::LeasedTable table_;
  FleetOptions options_;
  bool shared_;
};

// A name for this server in the leases: the host name, the process id and a random suffix.
std::string default_instance_id();

}  // namespace asr::server
