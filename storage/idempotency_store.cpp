#include "storage/idempotency_store.hpp"

namespace asr::storage {

namespace {
constexpr double kKeptSeconds = 86400.0;  // an answer is kept for a day
}  // namespace

std::optional<StoredAnswer> get_stored_answer(Connection& c, const std::string& route,
                                              const std::string& key) {
  auto st = c.prepare(
      "SELECT request_hash, status, content_type, location, body FROM idempotency_keys "
      "WHERE route = ?1 AND key = ?2 AND created_at > ?3");
  st.bind(1, route).bind(2, key).bind(3, utc_now_text(kKeptSeconds));
  if (!st.step()) return std::nullopt;
  return StoredAnswer{st.column_text(0), static_cast<int>(st.column_int(1)), st.column_text(2),
                      st.column_text(3), st.column_text(4)};
}

bool claim_key(Connection& c, const std::string& route, const std::string& key,
               const std::string& request_hash, double stale_seconds) {
  auto st = c.prepare(
      "INSERT INTO idempotency_keys(route, key, request_hash, status, content_type, body, "
      "created_at) VALUES (?1, ?2, ?3, 0, '', '', ?4) ON CONFLICT(route, key) DO UPDATE SET "
      "request_hash = excluded.request_hash, status = 0, content_type = '', location = '', "
      "body = '', created_at = excluded.created_at WHERE (idempotency_keys.status = 0 AND "
      "idempotency_keys.created_at < ?5) OR idempotency_keys.created_at <= ?6");
  st.bind(1, route)
      .bind(2, key)
      .bind(3, request_hash)
      .bind(4, utc_now_text())
      .bind(5, utc_now_text(stale_seconds))
      .bind(6, utc_now_text(kKeptSeconds))
      .run();
  return c.changes() > 0;
}

void release_key(Connection& c, const std::string& route, const std::string& key) {
  auto st = c.prepare("DELETE FROM idempotency_keys WHERE route = ?1 AND key = ?2 AND status = 0");
  st.bind(1, route).bind(2, key).run();
}

void store_answer(Connection& c, const std::string& route, const std::string& key,
                  const StoredAnswer& a) {
  auto old = c.prepare("DELETE FROM idempotency_keys WHERE created_at <= ?1");
  old.bind(1, utc_now_text(kKeptSeconds)).run();
  auto st = c.prepare(
      "INSERT INTO idempotency_keys(route, key, request_hash, status, content_type, location, "
      "body, created_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8) ON CONFLICT(route, key) DO "
      "UPDATE SET request_hash = excluded.request_hash, status = excluded.status, "
      "content_type = excluded.content_type, location = excluded.location, "
      "body = excluded.body, created_at = excluded.created_at");
  st.bind(1, route)
      .bind(2, key)
      .bind(3, a.request_hash)
      .bind(4, a.status)
      .bind(5, a.content_type)
      .bind(6, a.location)
      .bind(7, a.body)
      .bind(8, utc_now_text())
      .run();
}

}  // namespace asr::storage
