#pragma once
// The first answer to a request that carried an Idempotency-Key, by route and key, kept for a
// day: a client that retries (its answer was lost) gets it again instead of a second resource.
#include <optional>
#include <string>

#include "storage/connection.hpp"

namespace asr::storage {

struct StoredAnswer {
  std::string request_hash;  // of the request the key was first used with
  int status = 0;            // 0: its first request is still in progress (claim_key)
  std::string content_type;
  std::string location;
  std::string body;
};

std::optional<StoredAnswer> get_stored_answer(Connection& c, const std::string& route,
                                              const std::string& key);
// Claims the key for a request about to run (every server sharing the database sees the claim):
// true when it was free, or claimed more than `stale_seconds` ago by a request that never ended
// (its server stopped). The claim is an answer with status 0 until store_answer replaces it or
// release_key drops it.
bool claim_key(Connection& c, const std::string& route, const std::string& key,
               const std::string& request_hash, double stale_seconds);
void release_key(Connection& c, const std::string& route, const std::string& key);
// Stores the answer (and forgets answers older than a day).
void store_answer(Connection& c, const std::string& route, const std::string& key,
                  const StoredAnswer& answer);

}  // namespace asr::storage
