// What servers sharing one database keep in it for each other (issue 29), on both backends:
// session and job leases (claimed by one owner at a time, renewed, taken over once expired),
// cancels asked for through the database, the pending command of a client-driven robot and
// robot results relayed to the server running their session.
#include <catch2/catch.hpp>

#include "storage/database.hpp"
#include "storage/job_store.hpp"
#include "storage/lease_store.hpp"
#include "storage/session_store.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/test_database.hpp"

using namespace asr;
using namespace asr::storage;

namespace {

void add_session(Connection& c, const std::string& id) {
  SessionRow row;
  row.id = id;
  row.request = R"({"environment":"lab"})";
  row.state = "INIT";
  insert_session(c, row);
}

JobRow job(const std::string& id, const std::string& owner) {
  JobRow row;
  row.id = id;
  row.kind = "learn_model";
  row.category = "c";
  row.state = "queued";
  row.request = "{}";
  row.owner = owner;
  return row;
}

}  // namespace

TEST_CASE("a lease has one owner until it expires, then another may take it", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  add_session(*c, "s1");
  const std::string now = utc_now_text(), later = utc_now_text(-60), past = utc_now_text(60);
  CHECK(claim_lease(*c, LeasedTable::Sessions, "s1", "a", now, later));
  CHECK_FALSE(claim_lease(*c, LeasedTable::Sessions, "s1", "b", now, later));  // a holds it
  CHECK(claim_lease(*c, LeasedTable::Sessions, "s1", "a", now, later));  // renewed by its owner
  CHECK(session_lease(*c, "s1")->owner == "a");
  CHECK(renew_leases(*c, LeasedTable::Sessions, "a", past) ==
        std::vector<std::string>{"s1"});  // expired
  CHECK(renew_leases(*c, LeasedTable::Sessions, "b", later).empty());
  set_session_running(*c, "s1", true);
  CHECK(orphaned(*c, LeasedTable::Sessions, now, 10) == std::vector<std::string>{"s1"});
  CHECK(claim_lease(*c, LeasedTable::Sessions, "s1", "b", now, later));  // taken over
  CHECK(orphaned(*c, LeasedTable::Sessions, now, 10).empty());
  CHECK(session_lease(*c, "s1")->owner == "b");
  request_cancel(*c, LeasedTable::Sessions, "s1");
  CHECK(cancel_requests(*c, LeasedTable::Sessions, "b") == std::vector<std::string>{"s1"});
  CHECK(cancel_requests(*c, LeasedTable::Sessions, "a").empty());
  release_lease(*c, LeasedTable::Sessions, "s1", "a");  // not a's to give back
  CHECK(session_lease(*c, "s1")->owner == "b");
  release_lease(*c, LeasedTable::Sessions, "s1", "b");
  CHECK(session_lease(*c, "s1")->owner.empty());
  // A session holds its lease running or not; every lease of an owner is given back at once.
  add_session(*c, "s2");
  CHECK(claim_lease(*c, LeasedTable::Sessions, "s1", "a", now, later));
  CHECK(claim_lease(*c, LeasedTable::Sessions, "s2", "a", now, later));
  CHECK(renew_leases(*c, LeasedTable::Sessions, "a", later) ==
        std::vector<std::string>{"s1", "s2"});
  // Once both leases expired only the running one is taken over.
  CHECK(orphaned(*c, LeasedTable::Sessions, utc_now_text(-120), 10) ==
        std::vector<std::string>{"s1"});
  release_leases(*c, LeasedTable::Sessions, "a");
  CHECK(session_lease(*c, "s1")->owner.empty());
  CHECK(session_lease(*c, "s2")->owner.empty());
}

TEST_CASE("relayed robot results: stored once, answered once, withdrawn only unanswered",
          "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  add_session(*c, "s1");
  CHECK(session_pending_command(*c, "s1").empty());
  set_session_pending_command(*c, "s1", R"({"id":"c1-1","kind":"state"})");
  CHECK(session_pending_command(*c, "s1") == R"({"id":"c1-1","kind":"state"})");

  CHECK(relay_robot_result(*c, "s1", "c1-1", R"({"state":{}})"));
  CHECK_FALSE(relay_robot_result(*c, "s1", "c1-1", R"({"state":{"x":1}})"));  // waiting
  auto waiting = unanswered_robot_results(*c, "s1");
  REQUIRE(waiting.size() == 1);
  CHECK(waiting[0].result == R"({"state":{}})");
  CHECK(waiting[0].outcome == -1);
  RelayedRobotResult refused = waiting[0];
  refused.outcome = 3;
  refused.problem_pointer = "/result/state/configuration";
  refused.problem = "required";
  answer_robot_result(*c, "s1", refused);
  CHECK(unanswered_robot_results(*c, "s1").empty());
  auto back = relayed_robot_result(*c, "s1", "c1-1");
  REQUIRE(back);
  CHECK(back->problem_pointer == "/result/state/configuration");
  // A refused result is replaced by the next one; an accepted one is kept.
  CHECK(relay_robot_result(*c, "s1", "c1-1", R"({"state":{"x":2}})"));
  back = relayed_robot_result(*c, "s1", "c1-1");
  CHECK(back->outcome == -1);
  CHECK(back->problem.empty());
  RelayedRobotResult accepted = *back;
  accepted.outcome = 0;
  answer_robot_result(*c, "s1", accepted);
  accepted.outcome = 2;  // a second answer changes nothing
  answer_robot_result(*c, "s1", accepted);
  CHECK(relayed_robot_result(*c, "s1", "c1-1")->outcome == 0);
  CHECK_FALSE(relay_robot_result(*c, "s1", "c1-1", R"({"state":{"x":3}})"));
  CHECK_FALSE(withdraw_robot_result(*c, "s1", "c1-1"));  // answered
  CHECK(relay_robot_result(*c, "s1", "c1-2", "{}"));
  CHECK(withdraw_robot_result(*c, "s1", "c1-2"));
  CHECK_FALSE(relayed_robot_result(*c, "s1", "c1-2"));
  CHECK(delete_session(*c, "s1"));  // its results go with it
  CHECK_FALSE(relayed_robot_result(*c, "s1", "c1-1"));
}

TEST_CASE("job leases: the submitting server runs a job, another takes it over after expiry",
          "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const std::string now = utc_now_text(), later = utc_now_text(-60), past = utc_now_text(60);
  insert_job(*c, job("j1", "a"));
  insert_job(*c, job("j2", ""));
  CHECK(get_job(*c, "j1")->owner == "a");
  CHECK(claim_lease(*c, LeasedTable::Jobs, "j1", "a", now, later));
  CHECK_FALSE(claim_lease(*c, LeasedTable::Jobs, "j1", "b", now, later));
  // j2 has no owner: an orphan; j1 is not while a renews it.
  CHECK(orphaned(*c, LeasedTable::Jobs, now, 10) == std::vector<std::string>{"j2"});
  CHECK(renew_leases(*c, LeasedTable::Jobs, "a", past) == std::vector<std::string>{"j1"});
  CHECK(orphaned(*c, LeasedTable::Jobs, now, 10) == std::vector<std::string>{"j1", "j2"});
  CHECK(claim_lease(*c, LeasedTable::Jobs, "j1", "b", now, later));
  // a lost it: its writes are refused, b's are not.
  JobRow row = *get_job(*c, "j1");
  row.state = "succeeded";
  CHECK_FALSE(update_job_if_owner(*c, row, "a"));
  CHECK(get_job(*c, "j1")->state == "queued");
  request_cancel(*c, LeasedTable::Jobs, "j1");
  CHECK(cancel_requests(*c, LeasedTable::Jobs, "b") == std::vector<std::string>{"j1"});
  CHECK(update_job_if_owner(*c, row, "b"));
  CHECK(cancel_requests(*c, LeasedTable::Jobs, "b").empty());  // ended: nothing to cancel
  CHECK(renew_leases(*c, LeasedTable::Jobs, "b", later).empty());
  claim_lease(*c, LeasedTable::Jobs, "j2", "b", now, later);
  release_leases(*c, LeasedTable::Jobs, "b");
  CHECK(get_job(*c, "j2")->owner.empty());
  CHECK(get_job(*c, "j1")->owner == "b");  // ended jobs keep who ran them
}
