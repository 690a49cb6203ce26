#pragma once
// The first answer to a request that carried an Idempotency-Key, by route and key, kept for a
// day: a client that retries (its answer was lost) gets it again instead of a second resource.
#include <optional>
#include <string>

#include "storage/connection.hpp"

namespace asr::storage {

struct StoredAnswer {
  std::string request_hash;  // of the request the key was first used with
  int status = 0;
  std::string content_type;
  std::string location;
  std::string body;
};

std::optional<StoredAnswer> get_stored_answer(Connection& c, const std::string& route,
                                              const std::string& key);
// Stores the answer (and forgets answers older than a day).
void store_answer(Connection& c, const std::string& route, const std::string& key,
                  const StoredAnswer& answer);

}  // namespace asr::storage
