#include "server/service/session_manager.hpp"

#include "server/service/references.hpp"

#include <chrono>
#include <iostream>
#include <random>
#include <thread>

#include "codec/timestamp.hpp"
#include "engine/common/error.hpp"
#include "server/service/sim_world.hpp"
#include "storage/object_type_store.hpp"
#include "storage/postgres.hpp"
#include "storage/scene_store.hpp"
#include "storage/session_store.hpp"

namespace asr::server {

namespace {

using storage::Transaction;

std::vector<robot_adapters::RobotCall> to_calls(
    const std::vector<storage::SessionRobotCallRow>& rows) {
  std::vector<robot_adapters::RobotCall> out;
  for (const auto& r : rows)
    out.push_back({robot_adapters::robot_call_kind_from(r.kind), r.payload});
  return out;
}

// The spec's categories, or every category with a model.
std::vector<std::string> category_names(const SessionSpec& spec, storage::Connection& c) {
  std::vector<std::string> names = spec.categories;
  if (names.empty()) {
    for (const auto& cs : storage::list_categories(c)) {
      if (cs.has_model) names.push_back(cs.name);
    }
  }
  if (names.empty())
    throw InvalidArgument("/categories", "no scene category with a model to search for");
  return names;
}

void check_required_scenes(const search::SessionConfig& cfg,
                           const std::vector<search::CategoryModel>& models) {
  std::vector<std::string> names;
  for (const auto& m : models) names.push_back(m.name);
  for (std::size_t i = 0; i < cfg.required_scenes.size(); ++i) {
    const auto& cats = cfg.required_scenes[i].categories;
    for (std::size_t k = 0; k < cats.size(); ++k) {
      if (std::find(names.begin(), names.end(), cats[k]) != names.end()) continue;
      const auto hints = closest_names(cats[k], names);
      throw InvalidArgument(
          "/required_scenes/" + std::to_string(i) + "/categories/" + std::to_string(k),
          "'" + cats[k] + "' is not one of the session's categories" +
              (hints.empty() ? "" : " (did you mean '" + hints.front() + "'?)"));
    }
  }
}

}  // namespace

SessionManager::~SessionManager() {
  shutting_down_ = true;
  { std::lock_guard lock(fleet_mutex_); }
  fleet_wake_.notify_all();
  for (auto& t : fleet_threads_) t.join();
  if (resumer_.joinable()) resumer_.join();  // it stops between sessions
  std::lock_guard lock(mutex_);
  for (auto& [id, s] : live_) {
    s->stop_stepping();
    if (s->robot.commands) s->robot.port->stop();  // a client-driven robot's wait ends now
  }
  // executor_ is destroyed next: it joins the steps in progress.
}

std::shared_ptr<LiveSession> SessionManager::build(
    const std::string& id, SessionSpec spec, std::string request,
    std::vector<robot_adapters::RobotCall> recorded) {
  auto s = std::make_shared<LiveSession>();
  s->id = id;
  s->request = std::move(request);
  search::SessionConfig cfg = spec.config;
  auto robot = spec.robot;
  if (!recorded.empty()) robot.start.reset();  // the robot has moved since: it is asked

  robot_adapters::AdapterContext context;
  context.seed = cfg.seed;
  std::vector<search::CategoryModel> models;
  {
    auto c = db_.acquire();
    Transaction tx(*c, Transaction::Kind::Read);
    SimWorld world = load_sim_world(*c, spec.environment, cfg.nbv, "/environment");
    for (std::size_t i = 0; i < spec.categories.size(); ++i)
      require_category_reference(*c, spec.categories[i], "/categories/" + std::to_string(i));
    if (robot.kind == robot_adapters::AdapterKind::Sim && world.objects.empty())
      throw InvalidArgument("/environment", "the environment has no object placements to simulate");
    s->grid = std::move(world.grid);
    cfg.cost_grid = s->grid.get();
    context.cost_grid = s->grid.get();
    context.world = std::move(world.objects);
    context.types = std::move(world.types);
    spec.categories = category_names(spec, *c);
    for (const auto& n : spec.categories) {
      auto m = recognizers_.get(*c, n);  // NotFound for an unknown category
      if (!m) throw InvalidArgument("/categories", "scene category '" + n + "' has no model");
      s->models.push_back(m);
      s->demonstrations.push_back(
          std::make_unique<scene::Demonstration>(storage::load_category_demonstration(*c, n)));
      models.push_back({n, &m->recognizer, &m->predictor, s->demonstrations.back().get()});
    }
    cfg.recognition.rotation_invariant_types = storage::rotation_invariant_types(*c);
  }
  check_required_scenes(cfg, models);
  search::apply_object_types(cfg, context.types);
  s->robot = robot_adapters::make_adapter(robot, std::move(context));
  if (s->robot.commands)  // the session owns its robot: the pointer outlives the callback
    s->robot.commands->on_pending([this, raw = s.get()] {
      raw->wake_waiters();
      publish_pending(*raw);
    });
  if (!s->robot.deterministic)
    s->recorder =
        std::make_unique<robot_adapters::RecordingPort>(*s->robot.port, std::move(recorded));
  try {
    search::apply_capabilities(cfg, s->port().capabilities());
  } catch (const search::RobotError& e) {
    throw RobotUnavailable(std::string(search::robot_failure_name(e.failure())) + ": " + e.what() +
                           " (the robot at /robot)");
  }
  s->session = std::make_unique<search::AsrSession>(std::move(models), cfg, s->port());
  s->spec = std::move(spec);
  return s;
}

namespace {

// A lease taken for a request, given back when it ends unless a run or step took it on.
class LeaseGuard {
 public:
  LeaseGuard(SessionLeases& leases, std::string id) : leases_(leases), id_(std::move(id)) {}
  ~LeaseGuard() {
    if (kept_) return;
    try {
      leases_.release(id_);
    } catch (const std::exception&) {
      // It expires on its own.
    }
  }
  LeaseGuard(const LeaseGuard&) = delete;
  LeaseGuard& operator=(const LeaseGuard&) = delete;
  void keep() { kept_ = true; }

 private:
  SessionLeases& leases_;
  std::string id_;
  bool kept_ = false;
};

}  // namespace

SessionView SessionManager::create(SessionSpec spec, std::string request) {
  std::mt19937_64 rng(
      static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()) ^
      (counter_.fetch_add(1) * 0x9E3779B97F4A7C15ull));
  static const char* hex = "0123456789abcdef";
  std::string id = "s-";
  for (int i = 0; i < 12; ++i) id += hex[rng() & 15];
  {
    auto c = db_.acquire();
    if (limits_.retention_days > 0) {
      const auto gone = storage::delete_sessions_ended_before(*c, limits_.retention_days);
      std::lock_guard lock(mutex_);
      for (const auto& old : gone) live_.erase(old);
    }
    const int stored = storage::count_sessions(*c);
    if (stored >= limits_.max_sessions)
      throw Conflict("the server holds its limit of " + std::to_string(limits_.max_sessions) +
                     " sessions; delete ended ones (DELETE /v1/sessions/{id}) or raise "
                     "--max-sessions");
  }
  auto s = build(id, std::move(spec), std::move(request), {});
  {
    auto c = db_.acquire();
    Transaction tx(*c);
    storage::SessionRow row;
    row.id = id;
    row.request = s->request;
    row.state = search::state_name(s->session->state());
    row.summary = codec_.write_record({s->spec, capture_state(*s->session)});
    storage::insert_session(*c, row);
    tx.commit();
  }
  {
    // A shared database: written under the new session's lease, as every write of a session.
    leases_.claim(id);
    LeaseGuard lease(leases_, id);
    persist(*s);  // the robot's capabilities
  }
  std::lock_guard lock(mutex_);
  live_[id] = s;
  return view(*s);
}

void SessionManager::replay(LiveSession& s, int steps) {
  // The same seed, inputs and robot answers give the same state; a step that suspended the
  // session on a robot failure was followed by a resume if more steps came after it.
  for (int i = 0; i < steps; ++i) {
    if (s.session->step()) continue;
    if (!s.session->suspended() || i + 1 >= steps) break;
    s.session->resume();
  }
  if (s.recorder) s.recorder->take_new_calls();  // nothing new: all of them were replayed
  s.persisted_events = s.session->events().size();
}

std::shared_ptr<LiveSession> SessionManager::find_live(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto it = live_.find(id);
  return it == live_.end() ? nullptr : it->second;
}

std::shared_ptr<LiveSession> SessionManager::load(const std::string& id) {
  std::promise<std::shared_ptr<LiveSession>> mine;
  std::shared_future<std::shared_ptr<LiveSession>> theirs;
  {
    std::lock_guard lock(mutex_);
    if (auto it = live_.find(id); it != live_.end()) return it->second;
    if (auto it = loading_.find(id); it != loading_.end()) {
      theirs = it->second;
    } else {
      loading_.emplace(id, mine.get_future().share());
    }
  }
  if (theirs.valid()) return theirs.get();  // another request rebuilds it; its error is ours
  std::shared_ptr<LiveSession> s;
  try {
    s = rebuild(id);
  } catch (...) {
    mine.set_exception(std::current_exception());
    std::lock_guard lock(mutex_);
    loading_.erase(id);
    throw;
  }
  {
    std::lock_guard lock(mutex_);
    live_.emplace(id, s);
    loading_.erase(id);
  }
  mine.set_value(s);
  forget_if_ended(s);
  return s;
}

std::shared_ptr<LiveSession> SessionManager::rebuild(const std::string& id) {
  std::optional<storage::SessionRow> row;
  std::vector<storage::SessionRobotCallRow> calls;
  {
    auto c = db_.acquire();
    Transaction tx(*c, Transaction::Kind::Read);
    row = storage::get_session(*c, id);
    if (row) calls = storage::session_robot_calls(*c, id);
  }
  if (!row) throw NotFound("session", id);
  auto record = codec_.read_record(*row);
  if (!record) throw std::runtime_error("the stored record of session '" + id + "' cannot be read");
  auto s = build(id, std::move(record->spec), row->request, to_calls(calls));
  s->persisted_calls = static_cast<int>(calls.size());
  replay(*s, row->steps);
  // Cancelled between steps: the steps do not say so.
  if (row->outcome && s->session->reason() != row->reason) s->session->cancel(row->reason);
  s->snapshot = capture_state(*s->session);
  return s;
}

// Ended sessions stay in memory only while they are among the last few (a GET of an older one
// rebuilds it from the database; event streams keep theirs alive until they end).
void SessionManager::forget_if_ended(const std::shared_ptr<LiveSession>& s) {
  constexpr std::size_t kEndedKept = 32;
  if (s->running || s->session->state() != search::State::Finished || s->session->suspended())
    return;
  std::lock_guard lock(mutex_);
  ended_.push_back(s->id);
  while (ended_.size() > kEndedKept) {
    auto it = live_.find(ended_.front());
    if (it != live_.end() && !it->second->running) live_.erase(it);
    ended_.pop_front();
  }
}

void SessionManager::persist(LiveSession& s) {
  const auto& ev = s.session->events();
  std::vector<storage::SessionEventRow> rows;
  const std::string now = codec::utc_timestamp();
  for (std::size_t i = s.persisted_events; i < ev.size(); ++i) {
    rows.push_back({ev[i].id, search::event_kind_name(ev[i].kind), ev[i].from_state, ev[i].to_state,
                    ev[i].message, now, codec_.write_details(ev[i].details)});
  }
  std::vector<storage::SessionRobotCallRow> calls;
  if (s.recorder) {
    for (auto& call : s.recorder->take_new_calls())
      calls.push_back({robot_adapters::robot_call_kind_name(call.kind), std::move(call.payload)});
  }
  storage::SessionRow row;
  row.id = s.id;
  row.steps = s.session->steps();
  row.state = search::state_name(s.session->state());
  if (s.session->outcome() != search::Outcome::None)
    row.outcome = search::outcome_name(s.session->outcome());
  row.reason = s.session->reason();
  SessionState snapshot = capture_state(*s.session);
  row.summary = codec_.write_record({s.spec, snapshot});
  row.running = s.running && !s.one_step;
  {
    auto c = db_.acquire();
    Transaction tx(*c);
    if (leases_.shared()) {
      // Written only while this server holds the lease: a server that lost it (another took the
      // session over) stops here.
      const auto lease = storage::session_lease(*c, s.id);
      if (!lease || lease->owner != leases_.instance_id()) {
        s.lease_lost = true;
        s.stop_stepping();
        return;
      }
    }
    storage::update_session(*c, row, rows, calls, s.persisted_calls);
    storage::announce_session_change(*c, s.id);
    tx.commit();
  }
  s.persisted_events = ev.size();
  s.persisted_calls += static_cast<int>(calls.size());
  texts_.add(s.id, rows, static_cast<int>(ev.size()), /*only_if_streamed=*/true);
  {
    std::lock_guard lock(s.snapshot_mutex);
    s.snapshot = std::move(snapshot);
  }
  notify(s.id);
}

void SessionManager::mark_run(LiveSession& s, bool running) {
  auto c = db_.acquire();
  storage::set_session_running(*c, s.id, running);
}

SessionView SessionManager::view(LiveSession& s) {
  SessionView v{s.id, capture_state(*s.session), s.running.load(), false, std::nullopt, s.request};
  if (s.robot.commands) v.pending = s.robot.commands->pending();
  return v;
}

SessionView SessionManager::shown(LiveSession& s) {
  std::unique_lock lock(s.mutex, std::try_to_lock);
  if (lock.owns_lock()) return view(s);
  SessionView v;
  {
    std::lock_guard l(s.snapshot_mutex);
    v.state = s.snapshot;
  }
  v.id = s.id;
  v.request = s.request;
  v.running = s.running.load();
  // Thread-safe: the command a step in progress waits for.
  if (s.robot.commands) v.pending = s.robot.commands->pending();
  return v;
}

bool SessionManager::step_once(LiveSession& s, std::stop_token stop) {
  bool more = false;
  try {
    more = s.session->step(std::move(stop));
  } catch (const std::exception& e) {
    s.session->cancel(std::string("internal_error: ") + e.what());
  }
  if (s.session->interrupted()) {
    // Stopped inside a computation: the step did not happen and runs again whole after a
    // resume, so what it asked the robot (its state) is not part of the record.
    if (s.recorder) s.recorder->take_new_calls();
    return false;
  }
  // A client-driven robot's wait cut short by the shutdown is not a failure of the robot: the
  // step is not recorded and runs again after the restart.
  if (shutting_down_ && s.session->suspended()) return false;
  persist(s);
  return more;
}

void SessionManager::schedule(const std::shared_ptr<LiveSession>& s) {
  executor_.submit([this, s](std::stop_token stop) {
    bool more = false;
    {
      std::lock_guard lock(s->mutex);
      // The step's computation ends when the server stops or the session is stopped.
      std::stop_source step_stop;
      const std::stop_callback on_shutdown(stop, [&step_stop] { step_stop.request_stop(); });
      const std::stop_callback on_halt(s->halt.get_token(),
                                       [&step_stop] { step_stop.request_stop(); });
      if (!s->stop && !stop.stop_requested()) more = step_once(*s, step_stop.get_token());
    }
    if (more && !s->one_step && !s->stop && !stop.stop_requested()) {
      schedule(s);
      return;
    }
    {
      // Under the session's lock: a cancel sees the run either going on (its end gives the lease
      // back later) or ended (the lease given back: the cancel claims it again).
      std::lock_guard lock(s->mutex);
      // A run the server's stop ended stays marked: the next start (or another server sharing
      // the database, at once: the lease is given back) resumes it.
      if (!s->one_step && !stop.stop_requested() && !s->lease_lost) mark_run(*s, false);
      if (!s->lease_lost) leases_.release(s->id);
      s->running = false;
    }
    s->wake_waiters();
    notify(s->id);
    forget_if_ended(s);
  });
}

void SessionManager::wait_for_step(LiveSession& s) {
  // Until the step is done, or waits for a command of a client-driven robot (the client sees it
  // in the answer), or a minute has passed (the answer then says running).
  std::unique_lock lock(s.wait_mutex);
  s.step_news.wait_for(lock, std::chrono::seconds(60), [&s] {
    return !s.running || (s.robot.commands && s.robot.commands->pending());
  });
}

namespace {

// The command another server published for its client-driven robot, if any.
std::optional<robot_adapters::PendingCommand> published_command(const std::string& text) {
  const auto v = nlohmann::json::parse(text, nullptr, false);
  if (!v.is_object()) return std::nullopt;
  try {
    return robot_adapters::read_pending_command(v);
  } catch (const InvalidArgument&) {
    return std::nullopt;  // written by a newer server: shown by that one
  }
}

// A stored session that is not in memory, as its row and record show it.
SessionView stored_view(const storage::SessionRow& row, SessionState state) {
  SessionView v;
  v.id = row.id;
  v.state = std::move(state);
  // A run was in progress when the server stopped: `run` (or the resumer at start) goes on.
  v.interrupted = row.running && !row.outcome;
  v.request = row.request;
  return v;
}

}  // namespace

SessionView SessionManager::summary(const std::string& id) {
  if (auto s = find_live(id); s && (!leases_.shared() || s->running)) return shown(*s);
  std::optional<storage::SessionRow> row;
  {
    auto c = db_.acquire();
    row = storage::get_session(*c, id);
  }
  if (!row) throw NotFound("session", id);
  if (auto record = codec_.read_record(*row); record && record->state) {
    SessionView v = stored_view(*row, std::move(*record->state));
    if (const auto elsewhere = leases_.held_elsewhere(id)) {  // another server runs it now
      if (v.interrupted) v.running = true;
      v.interrupted = false;
      v.pending = published_command(elsewhere->pending_command);
    }
    return v;
  }
  return shown(*load(id));  // stored before records: rebuilt once
}

void SessionManager::require(const std::string& id) {
  if (find_live(id)) return;
  auto c = db_.acquire();
  if (!storage::get_session(*c, id)) throw NotFound("session", id);
}

std::vector<storage::SessionRow> SessionManager::list() {
  auto c = db_.acquire();
  return storage::list_sessions(*c);
}

int SessionManager::running() {
  std::lock_guard lock(mutex_);
  int n = 0;
  for (const auto& [id, s] : live_) n += s->running ? 1 : 0;
  return n;
}

void SessionManager::admit_run() {
  if (running() >= limits_.max_running_sessions)
    throw TooManyRunning(std::to_string(limits_.max_running_sessions) +
                         " sessions are running, the server's limit (--max-running-sessions); "
                         "retry when one has ended");
}

std::optional<SessionView> SessionManager::finished_record(const std::string& id) {
  if (find_live(id)) return std::nullopt;
  std::optional<storage::SessionRow> row;
  {
    auto c = db_.acquire();
    row = storage::get_session(*c, id);
  }
  if (!row) throw NotFound("session", id);
  auto record = codec_.read_record(*row);
  if (record && record->state && record->state->state == search::State::Finished)
    return stored_view(*row, std::move(*record->state));
  return std::nullopt;
}

SessionView SessionManager::step(const std::string& id) {
  if (finished_record(id)) throw Conflict("session '" + id + "' has finished");
  claim_or_conflict(id, "is running on server");
  LeaseGuard lease(leases_, id);
  auto s = load_current(id);
  admit_run();
  {
    std::lock_guard lock(s->mutex);
    if (s->running) throw Conflict("session '" + id + "' is running; cancel it or wait");
    if (s->session->suspended()) {
      s->session->resume();
      persist(*s);
    }
    if (s->session->state() == search::State::Finished)
      throw Conflict("session '" + id + "' has finished");
    s->one_step = true;
    s->running = true;
  }
  lease.keep();  // the step's end gives it back
  schedule(s);
  wait_for_step(*s);
  return shown(*s);
}

SessionView SessionManager::run(const std::string& id) {
  if (finished_record(id)) throw Conflict("session '" + id + "' has finished");
  if (!leases_.claim(id)) return summary(id);  // another server runs it
  LeaseGuard lease(leases_, id);
  auto s = load_current(id);
  if (!s->running) admit_run();
  {
    std::lock_guard lock(s->mutex);
    if (s->session->suspended()) {  // the robot failed before: try again where it stopped
      s->session->resume();
      persist(*s);
    }
    if (s->session->state() == search::State::Finished)
      throw Conflict("session '" + id + "' has finished");
    lease.keep();  // the run's end gives it back
    if (s->running.exchange(true)) return view(*s);
    s->one_step = false;
    mark_run(*s, true);
  }
  schedule(s);
  return shown(*s);
}

SessionView SessionManager::cancel(const std::string& id) {
  if (auto record = finished_record(id)) return *record;  // nothing to cancel
  if (!leases_.claim(id)) {  // its server cancels it at its next heartbeat
    leases_.request_cancel(id);
    return summary(id);
  }
  LeaseGuard lease(leases_, id);
  auto s = load_current(id);
  s->stop_stepping();
  s->port().stop();  // the robot stops; a call in progress returns
  std::lock_guard lock(s->mutex);
  // The run ended meanwhile and gave the lease back: it is claimed again (or another server
  // took the session, which then cancels it).
  if (!s->running && !leases_.claim(id)) {
    leases_.request_cancel(id);
    return view(*s);
  }
  s->session->cancel("cancelled");
  persist(*s);
  if (s->running) lease.keep();  // the run's end gives it back
  return view(*s);
}

void SessionManager::remove(const std::string& id) {
  if (const auto owner = leases_.other_owner(id))
    throw Conflict("session '" + id + "' is running on server '" + *owner + "'; cancel it first");
  std::shared_ptr<LiveSession> s;
  {
    std::lock_guard lock(mutex_);
    resume_due_.erase(id);
    auto it = live_.find(id);
    if (it != live_.end()) {
      s = it->second;
      live_.erase(it);
    }
  }
  if (s) {
    s->stop_stepping();
    if (s->running) s->port().stop();
    std::lock_guard lock(s->mutex);  // waits for a step in progress
  }
  bool deleted = false;
  {
    auto c = db_.acquire();
    Transaction tx(*c);
    deleted = storage::delete_session(*c, id);
    tx.commit();
  }
  texts_.forget(id);
  notify(id);  // its streams end
  if (!deleted) throw NotFound("session", id);
}

namespace {

// What a client gets for a result the server running its session answered.
bool relayed_answer(const storage::RelayedRobotResult& answer) {
  switch (static_cast<RelayOutcome>(answer.outcome)) {
    case RelayOutcome::Accepted:
      return false;
    case RelayOutcome::AlreadyAccepted:
      return true;
    case RelayOutcome::Invalid:
      throw InvalidArgument(answer.problem_pointer, answer.problem);
    case RelayOutcome::Refused:
      break;
  }
  throw Conflict(answer.problem);
}

}  // namespace

bool SessionManager::robot_result(const std::string& id, const std::string& command,
                                  const nlohmann::json& result) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    const auto elsewhere = leases_.held_elsewhere(id);  // its owner and the command it published
    if (!elsewhere) break;
    if (const auto duplicate = relay_robot_result(id, elsewhere->pending_command, command, result))
      return *duplicate;
  }
  return submit_robot_result(*load(id), command, result);
}

bool SessionManager::submit_robot_result(LiveSession& s, const std::string& command,
                                         const nlohmann::json& result) {
  if (!s.robot.commands)
    throw Conflict("session '" + s.id + "' drives its robot itself (adapter '" +
                   robot_adapters::adapter_kind_name(s.spec.robot.kind) +
                   "'); only adapter 'external' takes robot results");
  switch (s.robot.commands->submit(command, result)) {
    case robot_adapters::SubmitOutcome::Accepted:
      try {
        leases_.record_accepted(s.id, command, result.dump());
        publish_pending(s);
      } catch (const std::exception& e) {
        std::cerr << "asr-server: cannot share robot result of " << s.id << ": " << e.what()
                  << std::endl;
      }
      return false;
    case robot_adapters::SubmitOutcome::AlreadyAccepted:
      return true;
    case robot_adapters::SubmitOutcome::NotPending:
      break;
  }
  // Answered before, perhaps through another server (or before this server took the run over).
  if (const auto earlier = leases_.earlier_answer(s.id, command)) return relayed_answer(*earlier);
  const auto p = s.robot.commands->pending();
  throw Conflict("command '" + command + "' is not pending" +
                 (p ? " (the pending command is '" + p->id + "')" : " (no command is pending)"));
}

void SessionManager::publish_pending(LiveSession& s) {
  if (!leases_.shared() || !s.robot.commands) return;
  try {
    std::lock_guard lock(s.publish_mutex);  // the last write shows the command pending now
    const auto p = s.robot.commands->pending();
    leases_.publish_pending(s.id, p ? robot_adapters::write_pending_command(*p).dump() : "");
  } catch (const std::exception& e) {
    std::cerr << "asr-server: cannot publish the robot command of " << s.id << ": " << e.what()
              << std::endl;
  }
}

struct SessionManager::News {
  std::mutex m;
  std::condition_variable cv;
  bool woken = false, done = false;
  void finish() {
    std::lock_guard lock(m);
    done = true;
  }
};

// A result for a session another server runs: checked against the command that server
// published, stored for it, and its answer awaited (so the client gets the answer the owner
// gives, as if it had sent the result there).
std::optional<bool> SessionManager::relay_robot_result(const std::string& id,
                                                       const std::string& published_json,
                                                       const std::string& command,
                                                       const nlohmann::json& result) {
  const auto published = nlohmann::json::parse(published_json, nullptr, false);
  const std::string pending = published.is_object() ? published.value("id", "") : "";
  if (pending != command) {  // sent again after its answer, or a conflict
    if (const auto earlier = leases_.earlier_answer(id, command)) return relayed_answer(*earlier);
    throw Conflict("command '" + command + "' is not pending" +
                   (pending.empty() ? std::string(" (no command is pending)")
                                    : " (the pending command is '" + pending + "')"));
  }
  // Armed before the result is stored: the owner's answer is announced.
  const auto news = std::make_shared<News>();
  arm_news(id, news);
  struct Disarm {  // however the relay ends
    SessionManager& manager;
    const std::string& id;
    News& news;
    ~Disarm() {
      news.finish();
      manager.unwatch(id, &news);
    }
  } disarm{*this, id, *news};
  const auto answer = leases_.relay(id, command, result.dump(), [&](std::chrono::milliseconds t) {
    std::unique_lock lock(news->m);
    news->cv.wait_for(lock, t, [&] { return news->woken; });
    news->woken = false;
  });
  if (!answer) return std::nullopt;
  return relayed_answer(*answer);
}

void SessionManager::arm_news(const std::string& id, const std::shared_ptr<News>& news) {
  watch(id, news.get(), [this, id, news] {  // one-shot: armed again for the next
    {
      std::lock_guard lock(news->m);
      if (news->done) return;
      news->woken = true;
    }
    news->cv.notify_all();
    arm_news(id, news);
  });
}

// The results other servers relayed for a session this server runs, answered as if they had
// been sent here.
void SessionManager::deliver_relayed_results(const std::string& id) {
  const auto s = find_live(id);
  if (!s || !s->running || !s->robot.commands || !s->robot.commands->pending()) return;
  for (auto r : leases_.relayed_results(id)) {
    try {
      const bool before = submit_robot_result(*s, r.command_id, nlohmann::json::parse(r.result));
      r.outcome = static_cast<int>(before ? RelayOutcome::AlreadyAccepted : RelayOutcome::Accepted);
    } catch (const InvalidArgument& e) {
      r.outcome = static_cast<int>(RelayOutcome::Invalid);
      r.problem_pointer = e.pointer();
      r.problem = e.what();
    } catch (const Conflict& e) {
      r.outcome = static_cast<int>(RelayOutcome::Refused);
      r.problem = e.what();
    }
    leases_.answer(id, r);
  }
}

int SessionManager::migrate_records() {
  auto c = db_.acquire();
  Transaction tx(*c);
  int migrated = 0;
  for (const auto& listed : storage::list_sessions(*c)) {  // (without requests and records)
    const auto row = storage::get_session(*c, listed.id);
    if (!row || codec_.record_is_current(*row)) continue;
    const auto record = codec_.read_record(*row);
    if (!record || !record->state) continue;  // rebuilt when it is read
    storage::set_session_record(*c, row->id, codec_.write_record(*record));
    ++migrated;
  }
  tx.commit();
  return migrated;
}

// Whether the session will add events: it is stepping or will step (a run, a rebuild or a
// resumption is due). Checked before its events are read, so that an event persisted meanwhile
// is still read.
bool SessionManager::will_add_events(const std::string& id) {
  auto s = find_live(id);
  if (leases_.shared() && (!s || !s->running)) return leases_.runs_somewhere(id);
  if (s) {
    std::unique_lock lock(s->mutex, std::try_to_lock);  // a step in progress: more to come
    return !lock.owns_lock() || s->running ||
           (!s->stop && s->session->state() != search::State::Finished && !s->session->suspended());
  }
  std::lock_guard lock(mutex_);
  return loading_.contains(id) || resume_due_.contains(id);
}

SessionManager::EventsPage SessionManager::events(const std::string& id, int after, int limit) {
  const bool done = !will_add_events(id);
  std::vector<storage::SessionEventRow> rows;
  {
    auto c = db_.acquire();
    rows = storage::session_events(*c, id, after, limit);
  }
  const bool finished = done && static_cast<int>(rows.size()) < limit;
  return {std::move(rows), finished};
}

SessionManager::StreamPage SessionManager::stream_events(const std::string& id, int after,
                                                         int limit) {
  const bool done = !will_add_events(id);
  auto hit = texts_.find(id, after, limit);
  StreamPage page;
  page.events = std::move(hit.events);
  const int want = limit - static_cast<int>(page.events.size());
  // The cache is kept up to the last event only by the server that persists them: for a session
  // another server may step, the database has the last word.
  const auto live = find_live(id);
  const bool persisted_here = !leases_.shared() || (live && live->running);
  if ((hit.through_last && persisted_here) || want == 0) {
    page.finished = done && want > 0;
    return page;
  }
  // The rest from the database, kept for the session's other streams.
  const int from = page.events.empty() ? after : page.events.back().first;
  std::vector<storage::SessionEventRow> rows;
  {
    auto c = db_.acquire();
    rows = storage::session_events(*c, id, from, want);
  }
  const bool to_the_end = static_cast<int>(rows.size()) < want;
  const int last = to_the_end ? (rows.empty() ? from : rows.back().id) : -1;
  for (auto& e : texts_.add(id, rows, last)) page.events.push_back(std::move(e));
  page.finished = done && to_the_end;
  return page;
}

void SessionManager::watch(const std::string& id, const void* key, std::function<void()> wake) {
  std::lock_guard lock(watch_mutex_);
  watchers_[id][key] = std::move(wake);
}

void SessionManager::unwatch(const std::string& id, const void* key) {
  std::lock_guard lock(watch_mutex_);
  auto it = watchers_.find(id);
  if (it == watchers_.end()) return;
  it->second.erase(key);
  if (it->second.empty()) watchers_.erase(it);
}

void SessionManager::notify(const std::string& id) {
  std::map<const void*, std::function<void()>> woken;
  {
    std::lock_guard lock(watch_mutex_);
    auto it = watchers_.find(id);
    if (it == watchers_.end()) return;
    woken.swap(it->second);
    watchers_.erase(it);
  }
  for (const auto& [key, wake] : woken) wake();
}

void SessionManager::resume_interrupted(bool resume) {
  if (leases_.shared()) {
    fleet_threads_.emplace_back([this] { heartbeat_loop(); });
    fleet_threads_.emplace_back([this, resume] { takeover_loop(resume); });
    fleet_threads_.emplace_back([this] { listen_loop(); });
    return;
  }
  if (!resume) return;
  std::vector<std::string> ids;
  {
    auto c = db_.acquire();
    ids = storage::running_session_ids(*c);
  }
  if (ids.empty()) return;
  {
    std::lock_guard lock(mutex_);
    resume_due_.insert(ids.begin(), ids.end());
  }
  resumer_ = std::thread([this, ids] {
    for (const auto& id : ids) {
      if (shutting_down_) return;
      {
        std::lock_guard lock(mutex_);
        if (!resume_due_.contains(id)) continue;  // deleted meanwhile
      }
      try {
        auto s = load(id);
        if (s->session->state() == search::State::Finished) {
          mark_run(*s, false);
        } else {
          run(id);
        }
      } catch (const std::exception& e) {
        std::cerr << "asr-server: cannot resume session " << id << ": " << e.what() << std::endl;
      }
      {
        std::lock_guard lock(mutex_);
        resume_due_.erase(id);
      }
      notify(id);
    }
  });
}

std::shared_ptr<LiveSession> SessionManager::load_current(const std::string& id) {
  if (auto s = find_live(id); s && leases_.shared() && !s->running) {
    std::optional<storage::SessionRow> row;
    {
      auto c = db_.acquire();
      row = storage::get_session(*c, id);
    }
    std::unique_lock lock(s->mutex, std::try_to_lock);
    const bool behind =
        !row || !lock.owns_lock() || row->steps != s->session->steps() ||
        row->outcome.has_value() != (s->session->outcome() != search::Outcome::None);
    if (behind || s->lease_lost) {
      std::lock_guard l(mutex_);
      live_.erase(id);
    }
  }
  return load(id);
}

void SessionManager::claim_or_conflict(const std::string& id, const char* what) {
  if (leases_.claim(id)) return;
  const auto owner = leases_.other_owner(id);
  throw Conflict("session '" + id + "' " + what + " '" + owner.value_or("?") + "'");
}

void SessionManager::sleep_fleet(double seconds) {
  std::unique_lock lock(fleet_mutex_);
  fleet_wake_.wait_for(lock, std::chrono::duration<double>(seconds),
                       [this] { return shutting_down_.load(); });
}

// Every third of a lease: this server's leases renewed; a run whose lease another server took
// (this one was paused or cut off for longer than a lease) stops writing.
void SessionManager::heartbeat_loop() {
  while (!shutting_down_) {
    try {
      const auto held = leases_.renew();
      std::lock_guard lock(mutex_);
      for (auto& [id, s] : live_) {
        if (s->running && std::find(held.begin(), held.end(), id) == held.end()) {
          s->lease_lost = true;
          s->stop_stepping();
        }
      }
    } catch (const std::exception& e) {
      std::cerr << "asr-server: lease heartbeat failed: " << e.what() << std::endl;
    }
    sleep_fleet(leases_.lease_seconds() / 3);
  }
}

// Every second (half a lease if that is shorter): the cancels other servers asked for, then the
// runs whose server stopped renewing their leases (or gave them back when it stopped), resumed
// here. A cheap query: a run given back by a server's SIGTERM moves within about a second.
void SessionManager::takeover_loop(bool take_over) {
  while (!shutting_down_) {
    try {
      for (const auto& id : leases_.cancel_requests()) cancel(id);
      for (const auto& id : take_over ? leases_.take_orphans(4) : std::vector<std::string>{}) {
        if (shutting_down_) break;
        std::cerr << "asr-server: taking over session " << id << std::endl;
        try {
          run(id);
        } catch (const std::exception& e) {
          leases_.release(id);
          std::cerr << "asr-server: cannot take over session " << id << ": " << e.what()
                    << std::endl;
        }
        notify(id);
      }
    } catch (const std::exception& e) {
      std::cerr << "asr-server: session takeover failed: " << e.what() << std::endl;
    }
    sleep_fleet(std::min(1.0, leases_.lease_seconds() / 2));
  }
}

// The event streams here of sessions other servers run: woken by the database's notifications.
void SessionManager::listen_loop() {
  while (!shutting_down_) {
    try {
      storage::PostgresConnection c(db_.path());
      c.listen(storage::kSessionChannel);
      while (!shutting_down_) {
        for (const auto& id : c.wait_for_notifications(250)) {
          deliver_relayed_results(id);
          notify(id);
        }
      }
    } catch (const std::exception& e) {
      std::cerr << "asr-server: session notifications lost: " << e.what() << std::endl;
      sleep_fleet(1.0);
    }
  }
}

}  // namespace asr::server
