#pragma once
// ASR sessions of the server: built from their creation request, stepped on request or run to
// the end by the session executor, written to SQLite after every step, and rebuilt after a
// restart by replaying the recorded steps — against a fresh simulator (deterministic), or
// against the recorded answers of any other robot, which then takes over where it is.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "engine/search/asr_session.hpp"
#include "robot_adapters/adapter_factory.hpp"
#include "robot_adapters/recording_port.hpp"
#include "server/service/event_text_cache.hpp"
#include "server/service/recognizer_cache.hpp"
#include "server/service/session_executor.hpp"
#include "server/service/session_fleet.hpp"
#include "server/service/session_types.hpp"
#include "storage/database.hpp"
#include "storage/session_store.hpp"

namespace asr::server {

// What a server allows its sessions (serve's --max-sessions, --max-running-sessions,
// --session-retention-days, --session-threads), and how it shares them with the other servers
// of its database (--instance-id, --session-lease-seconds).
struct SessionLimits {
  int threads = 4;                // sessions stepping at the same time (the others queue)
  int max_sessions = 10000;       // stored sessions (creating more is a Conflict)
  int max_running_sessions = 64;  // with a run or step in progress (TooManyRunning beyond)
  double retention_days = 0;      // > 0: ended sessions older than this are deleted
  FleetOptions fleet;
};

struct LiveSession {
  std::mutex mutex;  // held while stepping; guards everything below but the atomics and snapshot
  std::string id;
  SessionSpec spec;     // its categories resolved
  std::string request;  // as the client sent it (JSON text)
  std::vector<std::shared_ptr<const CompiledModel>> models;
  std::vector<std::unique_ptr<scene::Demonstration>> demonstrations;
  std::unique_ptr<scene::CostGrid> grid;
  robot_adapters::Adapter robot;
  std::unique_ptr<robot_adapters::RecordingPort> recorder;  // robots that are not deterministic
  std::unique_ptr<search::AsrSession> session;
  std::size_t persisted_events = 0;
  int persisted_calls = 0;
  std::atomic<bool> running{false};     // a run or step job is queued or in progress
  std::atomic<bool> stop{false};        // cancel, delete or shutdown: no further steps
  std::stop_source halt;                // the same, for the step in progress: its computation ends
  std::atomic<bool> one_step{false};    // the job is a single step (POST step)
  std::atomic<bool> lease_lost{false};  // another server took it over: nothing more is written

  // A waiter for the step in progress (POST …/step) sleeps here until `running` ends or the
  // robot waits for a command of the client.
  std::mutex wait_mutex;
  std::condition_variable step_news;
  void wake_waiters() {
    { std::lock_guard lock(wait_mutex); }
    step_news.notify_all();
  }

  std::mutex publish_mutex;  // shared database: the pending command is published in order

  std::mutex snapshot_mutex;
  SessionState snapshot;  // after the last step, shown while a step is in progress

  search::RobotPort& port() { return recorder ? *recorder : *robot.port; }
  // No further steps, and the computation of the one in progress ends (it runs again if the
  // session is resumed).
  void stop_stepping() {
    stop = true;
    halt.request_stop();
  }
};

class SessionManager {
 public:
  SessionManager(storage::Database& db, RecognizerCache& recognizers, SessionLimits limits,
                 SessionCodec codec)
      : db_(db),
        recognizers_(recognizers),
        limits_(limits),
        codec_(std::move(codec)),
        texts_(32u << 20, codec_.event_text),
        leases_(db, limits_.fleet),
        executor_(limits.threads) {}
  ~SessionManager();  // stops running sessions between steps (their steps are persisted)
  SessionManager(const SessionManager&) = delete;
  SessionManager& operator=(const SessionManager&) = delete;

  // Creates a session from its checked spec; `request` is the creation request as sent (shown
  // back). Throws InvalidArgument/NotFound/Conflict, and RobotUnavailable when the robot does
  // not answer.
  SessionView create(SessionSpec spec, std::string request);
  // The session as it is now; one that is not in memory is read from its stored record (no
  // models needed, nothing rebuilt).
  SessionView summary(const std::string& id);
  std::vector<storage::SessionRow> list();  // every session, oldest first
  int running();                            // sessions with a run or step in progress
  SessionView step(const std::string& id);  // one step (waits for it, or for its robot command)
  // Queues the run; resumes a suspended session. Conflict when it has finished.
  SessionView run(const std::string& id);
  SessionView cancel(const std::string& id);
  void remove(const std::string& id);
  // The result of a client-driven robot's pending command (`adapter: external`), in the robot
  // protocol's JSON. Returns whether the command had been answered before (the answer is
  // idempotent); Conflict when it is not pending.
  bool robot_result(const std::string& id, const std::string& command_id,
                    const nlohmann::json& result);
  // Rewrites the records that older servers wrote in the current version (those that hold a
  // state; a session stored before records is rebuilt when it is read). Returns how many. Call
  // once, before serving.
  int migrate_records();
  // Throws NotFound unless the session exists (in memory or stored).
  void require(const std::string& id);
  // The events after `after`, up to `limit`, and whether the session will add no more (it has
  // finished, is suspended, deleted or not in memory, and no step is in progress or due).
  // Never waits.
  struct EventsPage {
    std::vector<storage::SessionEventRow> events;
    bool finished = false;
  };
  EventsPage events(const std::string& id, int after, int limit);
  // The same as text/event-stream pieces, from the texts every stream of a session shares.
  struct StreamPage {
    std::vector<std::pair<int, EventTextCache::Text>> events;
    bool finished = false;
  };
  StreamPage stream_events(const std::string& id, int after, int limit);
  // `wake` once when session `id` may have news; `key` replaces an earlier wake of the same
  // watcher. Works for sessions that are not in memory too (a later run wakes them).
  void watch(const std::string& id, const void* key, std::function<void()> wake);
  void unwatch(const std::string& id, const void* key);
  // Sessions whose run was in progress when the server last stopped (or was killed) run on
  // (`resume`), rebuilt one after the other on a background thread. Call once, after start.
  // With a shared database: the fleet's threads instead — heartbeats renewing this server's
  // leases, the takeover of runs whose server stopped renewing (`resume`; and cancels other
  // servers asked for), and a listener that wakes the event streams of sessions other servers
  // run.
  void resume_interrupted(bool resume = true);
  const SessionLeases& leases() const { return leases_; }

 private:
  // The session in memory, rebuilt from the database (replaying its steps) if it is not; one
  // rebuild at a time per session, however many requests ask. Throws NotFound.
  std::shared_ptr<LiveSession> load(const std::string& id);
  std::shared_ptr<LiveSession> rebuild(const std::string& id);
  std::shared_ptr<LiveSession> find_live(const std::string& id);
  // Shared database: the session in memory only if no other server has stepped it since (a
  // copy that is behind its row is dropped and rebuilt).
  std::shared_ptr<LiveSession> load_current(const std::string& id);
  // Shared database: the lease of `id` for this server, or Conflict naming its owner.
  void claim_or_conflict(const std::string& id, const char* what);
  void heartbeat_loop();
  void takeover_loop(bool take_over);
  void listen_loop();
  // Client-driven robots on a shared database: the session's pending command for the other
  // servers; a result for a session another server runs, relayed to it (nullopt: it did not
  // answer); the results relayed to this server, answered.
  void publish_pending(LiveSession& s);
  // `published_json`: the command the owner published (SessionLease::pending_command).
  std::optional<bool> relay_robot_result(const std::string& id, const std::string& published_json,
                                         const std::string& command_id,
                                         const nlohmann::json& result);
  void deliver_relayed_results(const std::string& id);
  // A waiter woken by every notification of a session (this server's own changes, or another
  // server's through the database) until it is done; arm_news watches for the next one.
  struct News;
  void arm_news(const std::string& id, const std::shared_ptr<News>& news);
  bool submit_robot_result(LiveSession& s, const std::string& command_id,
                           const nlohmann::json& result);
  void sleep_fleet(double seconds);             // returns early at shutdown
  void notify(const std::string& id);           // wakes the watchers of the session
  bool will_add_events(const std::string& id);  // a step is in progress or due
  void mark_run(LiveSession& s, bool running);  // the stored `running` flag
  // The record of a stored session that has finished and is not in memory (nothing to rebuild
  // for it), else nullopt; throws NotFound.
  std::optional<SessionView> finished_record(const std::string& id);
  std::shared_ptr<LiveSession> build(const std::string& id, SessionSpec spec, std::string request,
                                     std::vector<robot_adapters::RobotCall> recorded);
  void replay(LiveSession& s, int steps);
  void persist(LiveSession& s);
  SessionView view(LiveSession& s);   // as it is now (the session's mutex held)
  SessionView shown(LiveSession& s);  // the same, or the snapshot while a step is in progress
  bool step_once(LiveSession& s, std::stop_token stop);
  void schedule(const std::shared_ptr<LiveSession>& s);
  void wait_for_step(LiveSession& s);
  void admit_run();  // TooManyRunning when limits_.max_running_sessions run already
  void forget_if_ended(const std::shared_ptr<LiveSession>& s);  // bounded memory of ended ones

  storage::Database& db_;
  RecognizerCache& recognizers_;
  SessionLimits limits_;
  SessionCodec codec_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<LiveSession>> live_;
  std::map<std::string, std::shared_future<std::shared_ptr<LiveSession>>> loading_;
  std::set<std::string> resume_due_;  // interrupted runs the resumer has not taken up yet
  std::thread resumer_;
  // Who waits for news (event streams), by session id: called once after the next persisted
  // step or the end of a run, from the thread that did it.
  std::mutex watch_mutex_;
  std::map<std::string, std::map<const void*, std::function<void()>>> watchers_;
  EventTextCache texts_;           // the events streams send, shared (32 MB)
  std::deque<std::string> ended_;  // ended sessions kept in memory, oldest first
  std::atomic<std::uint64_t> counter_{0};
  std::atomic<bool> shutting_down_{false};
  SessionLeases leases_;
  std::vector<std::thread> fleet_threads_;
  std::mutex fleet_mutex_;
  std::condition_variable fleet_wake_;
  SessionExecutor executor_;  // last: destroyed (joined) first
};

}  // namespace asr::server
