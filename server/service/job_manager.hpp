#pragma once
// Background jobs (learning a model by topology optimisation, POST …/model with a trainer that
// takes long): queued, run one at a time on a thread of their own, their progress kept in memory
// for readers and written to the database now and then, their end written at once. A job that a
// stop or a crash cut short is found at the next start and run again from its request (the work
// is deterministic for its seed), or, with --no-resume, ended failed and `interrupted`. On a
// database that servers share, leases say which server runs a job (JobOptions::fleet).
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>

#include "codec/json_fields.hpp"
#include "engine/common/enum_names.hpp"
#include "server/service/leases.hpp"
#include "storage/database.hpp"
#include "storage/job_store.hpp"

namespace asr::server {

using json = nlohmann::json;

enum class JobState { Queued, Running, Succeeded, Failed, Cancelled };
inline constexpr EnumNames<JobState, 5> kJobStateNames{{{{JobState::Queued, "queued"},
                                                         {JobState::Running, "running"},
                                                         {JobState::Succeeded, "succeeded"},
                                                         {JobState::Failed, "failed"},
                                                         {JobState::Cancelled, "cancelled"}}}};
inline bool job_ended(JobState s) {
  return s != JobState::Queued && s != JobState::Running;
}

// What a job's work is told while it runs.
struct JobContext {
  const storage::JobRow& row;  // its request among it
  std::stop_token stop;        // cancel, deadline or shutdown
  // The work's progress (a JSON object); cheap to call often.
  std::function<void(json)> report;
};
// Does a job's work: returns its result (a JSON object) or throws (an asr::Error,
// asr::Cancelled once `stop` is requested).
using JobRunner = std::function<json(const JobContext&)>;

// How a job's failure is written down (the API's problem text): the exception that ended it
// (its work's, or the job service's own Unavailable when a deadline or a stop ended it) and the
// job's path.
using JobErrorText = std::function<std::string(std::exception_ptr, const std::string& instance)>;

struct JobOptions {
  int max_queued = 16;    // jobs waiting to run (a 429 beyond)
  int keep_ended = 1000;  // ended jobs kept in the database, newest first
  std::chrono::milliseconds progress_interval{200};  // readers see progress this often at most
  std::chrono::seconds persist_interval{2};          // progress reaches the database this often
  // Servers sharing one database (PostgreSQL): this server's name and lease time. A job runs
  // on the server it was submitted to, under a lease renewed by heartbeat; one whose server
  // stopped renewing is taken over by another (run again from its request); a cancel sent
  // elsewhere reaches its server through the database.
  FleetOptions fleet;
};

class JobManager {
 public:
  JobManager(storage::Database& db, JobRunner runner, JobErrorText error_text,
             JobOptions options = {});
  ~JobManager();  // the running job stops and stays unfinished (resumed at the next start)
  JobManager(const JobManager&) = delete;
  JobManager& operator=(const JobManager&) = delete;

  // Queues a job; its run is bounded by the request's `deadline_s` (none when absent). Returns
  // the resource. TooManyRunning when the queue is full.
  json submit(const std::string& kind, const std::string& category, const json& request);
  json get(const std::string& id);  // throws NotFound
  json list(int limit);             // newest first
  // Asks a job to end: a queued one ends at once, a running one at its next check. Conflict if
  // it has ended.
  json cancel(const std::string& id);
  // Deletes an ended job; Conflict while it is queued or running, NotFound if unknown.
  void remove(const std::string& id);
  // Jobs that had not ended when the server last stopped: queued again (`resume`) or ended
  // failed and interrupted. Call once, before serving. On a shared database: this server takes
  // over the jobs of servers that stopped renewing their leases (`resume`), and nothing else.
  void recover(bool resume);

  // For event streams: the job's resource and a number that grows with every change.
  struct Observation {
    std::uint64_t version = 0;
    json resource;
    bool ended = false;
  };
  Observation observe(const std::string& id);  // throws NotFound
  // `wake` once at the job's next change; `key` replaces an earlier wake of the same watcher.
  void watch(const std::string& id, const void* key, std::function<void()> wake);
  void unwatch(const std::string& id, const void* key);
  int active();  // queued or running

 private:
  struct Job {
    storage::JobRow row;
    std::stop_source stop;
    // LeaseLost: another server took the job over (this one was cut off from the database).
    enum class Why { None, Cancel, Deadline, Shutdown, LeaseLost } why = Why::None;
    std::uint64_t version = 1;
    std::string phase;  // of the progress shown last (a new phase is shown at once)
    // The progress reported last, shown or not: the job's end shows it (a run's last reports
    // fall within the interval of the one shown before them).
    json latest_progress;
    bool interrupted = false;  // a restart cut a run of it short: every progress says so
    std::chrono::steady_clock::time_point started, last_shown, last_persisted;
  };
  void work();                                // the runner thread
  void run(const std::shared_ptr<Job>& job);  // one job, start to end
  void end_state(Job& job, bool ok, const json& result, std::string error);
  void finish(const std::shared_ptr<Job>& job);  // writes its end, wakes its watchers
  // Writes the row; false when another server took the job over (shared database).
  bool persist(const storage::JobRow& row);
  // Shared database: heartbeats, cancels asked elsewhere, takeover, streams of remote jobs.
  void fleet_loop();
  void renew_leases();
  void take_orphans();
  void wake_remote_watchers();
  void lose(const std::shared_ptr<Job>& job);     // another server runs it now (mutex_ held)
  static void requeue(Job& job);                  // queued to run again, `interrupted`
  void changed(const std::shared_ptr<Job>& job);  // version + 1, wakes (mutex_ held)
  void on_progress(const std::shared_ptr<Job>& job, json progress);
  json resource(const storage::JobRow& row) const;
  std::chrono::milliseconds deadline_of(const storage::JobRow& row) const;

  storage::Database& db_;
  JobRunner runner_;
  JobErrorText error_text_;
  JobOptions options_;
  Leases leases_;  // of the jobs table (shared database: the jobs this server runs)
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::map<std::string, std::shared_ptr<Job>> active_;  // queued and running, by id
  std::map<std::string, std::map<const void*, std::function<void()>>> watchers_;
  std::uint64_t counter_ = 0;
  bool stopping_ = false;
  bool take_over_ = false;  // recover(true) on a shared database
  std::thread clock_;       // ends running jobs at their deadline
  std::thread fleet_;       // shared database: fleet_loop
  std::thread worker_;      // last: started when everything else exists
};

}  // namespace asr::server
