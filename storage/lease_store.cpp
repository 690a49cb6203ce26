#include "storage/lease_store.hpp"

namespace asr::storage {

namespace {

struct Rules {
  const char* name;
  const char* held;         // which of an owner's rows it holds ("" = all)
  const char* in_progress;  // rows another server may take over
  const char* oldest;       // the order of orphans
};

Rules rules(LeasedTable t) {
  switch (t) {
    case LeasedTable::Sessions:
      return {"sessions", "", "running = 1 AND outcome IS NULL", "updated_at, id"};
    case LeasedTable::Jobs:
      break;
  }
  return {"jobs", "state IN ('queued', 'running')", "state IN ('queued', 'running')",
          "created_at, id"};
}

// " AND (held)", or nothing when an owner holds every row it owns.
std::string and_held(const Rules& r) {
  return *r.held ? std::string(" AND (") + r.held + ")" : std::string();
}

std::vector<std::string> ids_of(Statement& st) {
  std::vector<std::string> ids;
  while (st.step()) ids.push_back(st.column_text(0));
  return ids;
}

}  // namespace

bool claim_lease(Connection& c, LeasedTable table, const std::string& id, const std::string& owner,
                 const std::string& now, const std::string& expires_at) {
  auto st = c.prepare(std::string("UPDATE ") + rules(table).name +
                      " SET owner = ?2, lease_expires_at = ?4 WHERE id = ?1 AND "
                      "(owner = '' OR owner = ?2 OR lease_expires_at < ?3)");
  st.bind(1, id).bind(2, owner).bind(3, now).bind(4, expires_at).run();
  return c.changes() > 0;
}

std::vector<std::string> renew_leases(Connection& c, LeasedTable table, const std::string& owner,
                                      const std::string& expires_at) {
  const Rules r = rules(table);
  auto st =
      c.prepare(std::string("UPDATE ") + r.name + " SET lease_expires_at = ?2 WHERE owner = ?1" +
                and_held(r) + " RETURNING id");
  st.bind(1, owner).bind(2, expires_at);
  return ids_of(st);
}

void release_lease(Connection& c, LeasedTable table, const std::string& id,
                   const std::string& owner) {
  auto st = c.prepare(std::string("UPDATE ") + rules(table).name +
                      " SET owner = '', lease_expires_at = '' WHERE id = ?1 AND owner = ?2");
  st.bind(1, id).bind(2, owner).run();
}

void release_leases(Connection& c, LeasedTable table, const std::string& owner) {
  const Rules r = rules(table);
  auto st = c.prepare(std::string("UPDATE ") + r.name +
                      " SET owner = '', lease_expires_at = '' WHERE owner = ?1" + and_held(r));
  st.bind(1, owner).run();
}

std::vector<std::string> orphaned(Connection& c, LeasedTable table, const std::string& now,
                                  int limit) {
  const Rules r = rules(table);
  auto st =
      c.prepare(std::string("SELECT id FROM ") + r.name + " WHERE " + r.in_progress +
                " AND (owner = '' OR lease_expires_at < ?1) ORDER BY " + r.oldest + " LIMIT ?2" +
                (c.dialect() == Dialect::Postgres ? " FOR UPDATE SKIP LOCKED" : ""));
  st.bind(1, now).bind(2, limit);
  return ids_of(st);
}

void request_cancel(Connection& c, LeasedTable table, const std::string& id) {
  auto st = c.prepare(std::string("UPDATE ") + rules(table).name +
                      " SET cancel_requested = 1 WHERE id = ?1");
  st.bind(1, id).run();
}

std::vector<std::string> cancel_requests(Connection& c, LeasedTable table,
                                         const std::string& owner) {
  const Rules r = rules(table);
  auto st = c.prepare(std::string("SELECT id FROM ") + r.name +
                      " WHERE owner = ?1 AND cancel_requested = 1" + and_held(r) + " ORDER BY id");
  st.bind(1, owner);
  return ids_of(st);
}

}  // namespace asr::storage
