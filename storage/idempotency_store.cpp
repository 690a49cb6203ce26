#include "storage/idempotency_store.hpp"

namespace asr::storage {

std::optional<StoredAnswer> get_stored_answer(Connection& c, const std::string& route,
                                              const std::string& key) {
  auto st = c.prepare(
      "SELECT request_hash, status, content_type, location, body FROM idempotency_keys "
      "WHERE route = ?1 AND key = ?2 AND created_at > strftime('%Y-%m-%dT%H:%M:%fZ','now','-1 "
      "day')");
  st.bind(1, route).bind(2, key);
  if (!st.step()) return std::nullopt;
  return StoredAnswer{st.column_text(0), static_cast<int>(st.column_int(1)), st.column_text(2),
                      st.column_text(3), st.column_text(4)};
}

void store_answer(Connection& c, const std::string& route, const std::string& key,
                  const StoredAnswer& a) {
  c.exec(
      "DELETE FROM idempotency_keys WHERE created_at <= "
      "strftime('%Y-%m-%dT%H:%M:%fZ','now','-1 day')");
  auto st = c.prepare(
      "INSERT OR REPLACE INTO idempotency_keys(route, key, request_hash, status, content_type, "
      "location, body) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  st.bind(1, route)
      .bind(2, key)
      .bind(3, a.request_hash)
      .bind(4, a.status)
      .bind(5, a.content_type)
      .bind(6, a.location)
      .bind(7, a.body)
      .run();
}

}  // namespace asr::storage
