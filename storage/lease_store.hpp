#pragma once
// Leases (servers sharing one database): a row of leased work — a session, a job — names the
// server that runs it (`owner`, "" = none) and when that server's lease expires
// (`lease_expires_at`, UTC text as utc_now_text). A server runs the row only while it holds the
// lease, renews its leases by heartbeat, and takes over a row in progress whose lease expired.
// One implementation for every leased table: the table says which of an owner's rows it holds
// (renewed, given back, asked to cancel) and which rows are in progress (taken over).
#include <string>
#include <vector>

#include "storage/connection.hpp"

namespace asr::storage {

enum class LeasedTable {
  Sessions,  // holds every session it owns; in progress: running, no outcome
  Jobs,      // holds its unfinished jobs (queued or running); in progress: the same
};

// Takes (or renews) the lease of `id` for `owner` until `expires_at` unless another owner holds
// one that expires after `now`; whether `owner` holds it now.
bool claim_lease(Connection& c, LeasedTable table, const std::string& id, const std::string& owner,
                 const std::string& now, const std::string& expires_at);
// Renews the leases `owner` holds; their ids.
std::vector<std::string> renew_leases(Connection& c, LeasedTable table, const std::string& owner,
                                      const std::string& expires_at);
// Gives back the lease of `id` if `owner` holds it.
void release_lease(Connection& c, LeasedTable table, const std::string& id,
                   const std::string& owner);
// Gives back every lease `owner` holds (a server that stops, or starts again under its name):
// another server takes the rows over at once.
void release_leases(Connection& c, LeasedTable table, const std::string& owner);
// Rows in progress whose lease expired before `now` or was never taken, oldest first, at most
// `limit` (PostgreSQL: rows other servers are taking now are skipped); their ids.
std::vector<std::string> orphaned(Connection& c, LeasedTable table, const std::string& now,
                                  int limit);
// A cancel for the owner to carry out at its next heartbeat, and the ids of the rows `owner`
// holds that were asked to cancel.
void request_cancel(Connection& c, LeasedTable table, const std::string& id);
std::vector<std::string> cancel_requests(Connection& c, LeasedTable table,
                                         const std::string& owner);

}  // namespace asr::storage
