#include "server/service/job_manager.hpp"

#include <algorithm>
#include <functional>
#include <iostream>
#include <random>

#include "codec/timestamp.hpp"
#include "engine/common/error.hpp"

namespace asr::server {

namespace {

std::string new_job_id(std::uint64_t counter) {
  std::mt19937_64 rng(
      static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()) ^
      (counter * 0x9E3779B97F4A7C15ull));
  static const char* hex = "0123456789abcdef";
  std::string id = "j-";
  for (int i = 0; i < 12; ++i) id += hex[rng() & 15];
  return id;
}

json parsed_or(const std::string& text, json fallback) {
  if (text.empty()) return fallback;
  json j = json::parse(text, nullptr, false);
  return j.is_discarded() ? fallback : j;
}

JobState state_of(const storage::JobRow& row) {
  return kJobStateNames.parse(row.state).value_or(JobState::Failed);
}

}  // namespace

JobManager::JobManager(storage::Database& db, JobRunner runner, JobErrorText error_text,
                       JobOptions options)
    : db_(db),
      runner_(std::move(runner)),
      error_text_(std::move(error_text)),
      options_(std::move(options)),
      leases_(db, storage::LeasedTable::Jobs, options_.fleet) {
  clock_ = std::thread([this] {
    std::unique_lock lock(mutex_);
    while (!stopping_) {
      cv_.wait_for(lock, std::chrono::milliseconds(100));
      const auto now = std::chrono::steady_clock::now();
      for (auto& [id, job] : active_) {
        const auto limit = deadline_of(job->row);
        if (state_of(job->row) == JobState::Running && limit.count() > 0 &&
            job->why == Job::Why::None && now - job->started > limit) {
          job->why = Job::Why::Deadline;
          job->stop.request_stop();
        }
      }
    }
  });
  if (leases_.shared()) fleet_ = std::thread([this] { fleet_loop(); });
  worker_ = std::thread([this] { work(); });
}

JobManager::~JobManager() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    for (auto& [id, job] : active_) {
      if (job->why == Job::Why::None) job->why = Job::Why::Shutdown;
      job->stop.request_stop();
    }
  }
  cv_.notify_all();
  worker_.join();
  clock_.join();
  if (!leases_.shared()) return;
  fleet_.join();
  try {  // another server takes the unfinished jobs over at once
    leases_.release_all();
  } catch (const std::exception& e) {
    std::cerr << "asr-server: cannot give back job leases (they expire): " << e.what() << std::endl;
  }
}

std::chrono::milliseconds JobManager::deadline_of(const storage::JobRow& row) const {
  const json request = parsed_or(row.request, json::object());
  const auto it = request.find("deadline_s");
  if (it == request.end() || !it->is_number()) return std::chrono::milliseconds(0);
  return std::chrono::milliseconds(static_cast<long long>(it->get<double>() * 1000.0));
}

json JobManager::resource(const storage::JobRow& row) const {
  const JobState state = state_of(row);
  json out = {{"id", row.id},
              {"kind", row.kind},
              {"category", row.category},
              {"state", kJobStateNames.name(state)},
              {"request", parsed_or(row.request, json::object())},
              {"progress", parsed_or(row.progress, json::object())},
              {"result", state == JobState::Succeeded ? parsed_or(row.result, nullptr) : nullptr},
              {"error", row.error.empty() ? json(nullptr) : parsed_or(row.error, nullptr)},
              {"attempts", row.attempts},
              {"created_at", row.created_at},
              {"started_at", row.started_at.empty() ? json(nullptr) : json(row.started_at)},
              {"finished_at", row.finished_at.empty() ? json(nullptr) : json(row.finished_at)},
              {"links",
               {{"self", "/v1/jobs/" + row.id},
                {"events", "/v1/jobs/" + row.id + "/events"},
                {"cancel", "/v1/jobs/" + row.id + "/cancel"},
                {"model", "/v1/scene-categories/" + row.category + "/model"}}}};
  return out;
}

json JobManager::submit(const std::string& kind, const std::string& category, const json& request) {
  auto job = std::make_shared<Job>();
  job->row.kind = kind;
  job->row.category = category;
  job->row.state = std::string(kJobStateNames.name(JobState::Queued));
  job->row.request = request.dump();
  job->row.progress = json{{"phase", "queued"}}.dump();
  job->row.created_at = codec::utc_timestamp();
  std::lock_guard lock(mutex_);
  if (static_cast<int>(queue_.size()) >= options_.max_queued) {
    throw TooManyRunning(std::to_string(queue_.size()) +
                         " jobs are waiting to run, the most this server queues; retry when "
                         "one has ended");
  }
  job->row.id = new_job_id(++counter_);
  if (leases_.shared()) job->row.owner = leases_.instance_id();
  {
    auto c = db_.acquire();
    storage::Transaction tx(*c);
    storage::prune_jobs(*c, options_.keep_ended);
    storage::insert_job(*c, job->row);
    if (leases_.shared())
      storage::claim_lease(*c, storage::LeasedTable::Jobs, job->row.id, job->row.owner,
                           storage::utc_now_text(), leases_.expiry());
    tx.commit();
  }
  active_.emplace(job->row.id, job);
  queue_.push_back(job);
  cv_.notify_all();
  return resource(job->row);
}

json JobManager::get(const std::string& id) {
  return observe(id).resource;
}

JobManager::Observation JobManager::observe(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    if (const auto it = active_.find(id); it != active_.end())
      return {it->second->version, resource(it->second->row), false};
  }
  auto c = db_.acquire();
  const auto row = storage::get_job(*c, id);
  if (!row) throw NotFound("job", id);
  // A job in neither place has ended (or belongs to a server that is still recovering it).
  // Its version changes with what another server writes (its streams here poll the database).
  const std::uint64_t version =
      std::hash<std::string>{}(row->updated_at + row->state + row->progress) | (1ull << 63);
  return {version, resource(*row), job_ended(state_of(*row))};
}

json JobManager::list(int limit) {
  std::vector<storage::JobRow> rows;
  {
    auto c = db_.acquire();
    rows = storage::list_jobs(*c, limit);
  }
  json out = json::array();
  std::lock_guard lock(mutex_);
  for (auto& row : rows) {
    const auto it = active_.find(row.id);
    out.push_back(resource(it != active_.end() ? it->second->row : row));
  }
  return {{"jobs", std::move(out)}};
}

json JobManager::cancel(const std::string& id) {
  std::shared_ptr<Job> job;
  {
    std::lock_guard lock(mutex_);
    const auto it = active_.find(id);
    if (it != active_.end()) job = it->second;
    // A job whose end is being stored is still in memory: it has ended all the same.
    if (job && job_ended(state_of(job->row)))
      throw Conflict("job '" + id + "' has ended (" + job->row.state +
                     "): there is nothing to cancel");
    if (job && state_of(job->row) == JobState::Running) {
      if (job->why == Job::Why::None) job->why = Job::Why::Cancel;
      job->stop.request_stop();
      return resource(job->row);
    }
    if (job) {  // queued: it ends here and now
      std::erase(queue_, job);
      job->why = Job::Why::Cancel;
    }
  }
  if (!job) {
    const json stored = get(id);  // NotFound, an ended job, or one another server runs
    if (leases_.shared() &&
        !job_ended(
            kJobStateNames.parse(stored["state"].get<std::string>()).value_or(JobState::Failed))) {
      leases_.request_cancel(id);  // its server cancels it within a second
      return stored;
    }
    throw Conflict("job '" + id + "' has ended (" + stored["state"].get<std::string>() +
                   "): there is nothing to cancel");
  }
  finish(job);
  return get(id);
}

void JobManager::remove(const std::string& id) {
  const auto refuse = [&id](const std::string& where) {
    return Conflict("job '" + id + "' has not ended" + where + ": POST /v1/jobs/" + id +
                    "/cancel first, then delete it");
  };
  {
    std::lock_guard lock(mutex_);
    if (active_.count(id)) throw refuse("");
  }
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  const auto row = storage::get_job(*c, id);
  if (!row) throw NotFound("job", id);
  if (!job_ended(state_of(*row)))  // another server runs it
    throw refuse(row->owner.empty() ? "" : " (it runs on server '" + row->owner + "')");
  storage::delete_job(*c, id);
  tx.commit();
}

// A job cut short (by a stop, or by the death of the server that ran it), queued to run again
// from its request.
void JobManager::requeue(Job& job) {
  job.row.state = std::string(kJobStateNames.name(JobState::Queued));
  job.interrupted = true;
  json progress = parsed_or(job.row.progress, json::object());
  progress["phase"] = "queued";
  progress["interrupted"] = true;
  job.row.progress = progress.dump();
}

void JobManager::recover(bool resume) {
  // A shared database's unfinished jobs may be running on another server: only those whose
  // lease expired are taken over (by fleet_loop).
  if (leases_.shared()) {
    std::lock_guard lock(mutex_);
    take_over_ = resume;
    return;
  }
  std::vector<storage::JobRow> rows;
  {
    auto c = db_.acquire();
    rows = storage::unfinished_jobs(*c);
  }
  for (auto& row : rows) {
    auto job = std::make_shared<Job>();
    job->row = std::move(row);
    const std::string was = job->row.state;
    if (!resume) {
      job->row.state = std::string(kJobStateNames.name(JobState::Failed));
      job->row.finished_at = codec::utc_timestamp();
      json progress = parsed_or(job->row.progress, json::object());
      progress["interrupted"] = true;
      job->row.progress = progress.dump();
      job->row.error = error_text_(std::make_exception_ptr(Unavailable(
                                       "the server stopped while the job was " + was +
                                       " and was started with --no-resume; submit it again")),
                                   "/v1/jobs/" + job->row.id);
      persist(job->row);
      continue;
    }
    requeue(*job);
    persist(job->row);
    std::lock_guard lock(mutex_);
    active_.emplace(job->row.id, job);
    queue_.push_back(job);
  }
  cv_.notify_all();
}

void JobManager::watch(const std::string& id, const void* key, std::function<void()> wake) {
  std::lock_guard lock(mutex_);
  watchers_[id][key] = std::move(wake);
}

void JobManager::unwatch(const std::string& id, const void* key) {
  std::lock_guard lock(mutex_);
  const auto it = watchers_.find(id);
  if (it == watchers_.end()) return;
  it->second.erase(key);
  if (it->second.empty()) watchers_.erase(it);
}

int JobManager::active() {
  std::lock_guard lock(mutex_);
  return static_cast<int>(active_.size());
}

bool JobManager::persist(const storage::JobRow& row) {
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  bool written = true;
  if (leases_.shared())
    written = storage::update_job_if_owner(*c, row, leases_.instance_id());
  else
    storage::update_job(*c, row);
  tx.commit();
  return written;
}

void JobManager::changed(const std::shared_ptr<Job>& job) {
  ++job->version;
  job->last_shown = std::chrono::steady_clock::now();
  const auto it = watchers_.find(job->row.id);
  if (it == watchers_.end()) return;
  auto wakes = std::move(it->second);
  watchers_.erase(it);
  for (auto& [key, wake] : wakes) wake();  // each posts to its stream; never blocks
}

void JobManager::work() {
  while (true) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      job = queue_.front();
      queue_.pop_front();
      job->row.state = std::string(kJobStateNames.name(JobState::Running));
      job->row.started_at = codec::utc_timestamp();
      job->row.attempts += 1;
      job->started = job->last_persisted = std::chrono::steady_clock::now();
      json progress = {{"phase", "starting"}, {"elapsed_s", 0.0}};
      job->latest_progress = nullptr;  // this run's reports only
      if (job->interrupted) progress["interrupted"] = true;
      job->row.progress = progress.dump();
      changed(job);
    }
    if (!persist(job->row)) {
      std::lock_guard lock(mutex_);
      lose(job);
      continue;
    }
    run(job);
  }
}

void JobManager::on_progress(const std::shared_ptr<Job>& job, json progress) {
  const auto now = std::chrono::steady_clock::now();
  progress["elapsed_s"] = std::chrono::duration<double>(now - job->started).count();
  if (job->interrupted) progress["interrupted"] = true;
  std::optional<storage::JobRow> to_persist;
  {
    std::lock_guard lock(mutex_);
    job->latest_progress = progress;
    const std::string phase = progress.value("phase", "");
    const bool new_phase = phase != job->phase;
    if (!new_phase && now - job->last_shown < options_.progress_interval) return;
    job->phase = phase;
    job->row.progress = progress.dump();
    changed(job);
    // A new phase reaches the database at once (readers on other servers see it), the rest now
    // and then.
    if (new_phase || now - job->last_persisted >= options_.persist_interval) {
      job->last_persisted = now;
      to_persist = job->row;
    }
  }
  if (to_persist && !persist(*to_persist)) {
    std::lock_guard lock(mutex_);
    if (job->why == Job::Why::None) job->why = Job::Why::LeaseLost;
    job->stop.request_stop();
  }
}

void JobManager::run(const std::shared_ptr<Job>& job) {
  json result;
  std::string error;
  bool ok = false;
  try {
    const storage::JobRow row = [&] {
      std::lock_guard lock(mutex_);
      return job->row;
    }();
    result = runner_(JobContext{row, job->stop.get_token(),
                                [this, job](json p) { on_progress(job, std::move(p)); }});
    ok = true;
  } catch (const Cancelled&) {
  } catch (...) {
    error = error_text_(std::current_exception(), "/v1/jobs/" + job->row.id);
  }
  {
    std::lock_guard lock(mutex_);
    if (job->why == Job::Why::Shutdown) return;  // stays unfinished: resumed at the next start
    if (job->why == Job::Why::LeaseLost) return lose(job);
    end_state(*job, ok, result, error);
  }
  finish(job);
}

// The state a run ended in: what it returned, unless it was asked to stop (mutex_ held).
void JobManager::end_state(Job& job, bool ok, const json& result, std::string error) {
  const std::string instance = "/v1/jobs/" + job.row.id;
  if (ok && job.why == Job::Why::None) {
    job.row.state = std::string(kJobStateNames.name(JobState::Succeeded));
    job.row.result = result.dump();
    return;
  }
  if (job.why == Job::Why::Cancel) {
    job.row.state = std::string(kJobStateNames.name(JobState::Cancelled));
    return;
  }
  job.row.state = std::string(kJobStateNames.name(JobState::Failed));
  if (job.why == Job::Why::Deadline) {
    error = error_text_(
        std::make_exception_ptr(Unavailable("the job ran past its deadline of " +
                                            json(deadline_of(job.row).count() / 1000.0).dump() +
                                            " s (deadline_s) and was stopped; nothing was stored")),
        instance);
  } else if (error.empty()) {
    error = error_text_(
        std::make_exception_ptr(std::logic_error("the job stopped without a result")), instance);
  }
  job.row.error = std::move(error);
}

void JobManager::finish(const std::shared_ptr<Job>& job) {
  storage::JobRow row;
  {
    std::lock_guard lock(mutex_);
    if (!job_ended(state_of(job->row)))
      job->row.state = std::string(kJobStateNames.name(JobState::Cancelled));
    job->row.finished_at = codec::utc_timestamp();
    json progress = job->latest_progress.is_object() ? job->latest_progress
                                                     : parsed_or(job->row.progress, json::object());
    progress["phase"] = "ended";
    progress.erase("remaining_s_at_most");
    if (!job->row.started_at.empty())
      progress["elapsed_s"] =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - job->started).count();
    job->row.progress = progress.dump();
    row = job->row;
  }
  // The end is stored before anyone reads it from memory no more (unless another server took
  // the job over: its end is that server's).
  const bool written = persist(row);
  std::lock_guard lock(mutex_);
  if (!written) return lose(job);
  active_.erase(row.id);
  changed(job);
}

void JobManager::lose(const std::shared_ptr<Job>& job) {
  std::cerr << "asr-server: job " << job->row.id << " runs on another server now" << std::endl;
  std::erase(queue_, job);
  active_.erase(job->row.id);
  changed(job);  // its readers read the database
}

// Every third of a lease (a second at most): this server's leases renewed, the cancels other
// servers asked for carried out, the jobs of servers that stopped renewing taken over, and the
// event streams here of jobs other servers run woken (they read the database).
void JobManager::fleet_loop() {
  const auto period = std::chrono::milliseconds(
      static_cast<long long>(std::min(1.0, leases_.lease_seconds() / 3) * 1000));
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    lock.unlock();
    try {
      renew_leases();
      for (const auto& id : leases_.cancel_requests()) {
        try {
          cancel(id);
        } catch (const Error&) {  // ended meanwhile
        }
      }
      take_orphans();
    } catch (const std::exception& e) {
      std::cerr << "asr-server: job leases: " << e.what() << std::endl;
    }
    lock.lock();
    wake_remote_watchers();
    cv_.wait_for(lock, period, [this] { return stopping_; });
  }
}

void JobManager::renew_leases() {
  const std::vector<std::string> held = leases_.renew();
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<Job>> lost;
  for (auto& [id, job] : active_) {
    if (std::find(held.begin(), held.end(), id) != held.end() || job_ended(state_of(job->row)))
      continue;
    if (state_of(job->row) == JobState::Running) {
      if (job->why == Job::Why::None) job->why = Job::Why::LeaseLost;
      job->stop.request_stop();  // its run ends without writing
    } else {
      lost.push_back(job);
    }
  }
  for (const auto& job : lost) lose(job);
}

void JobManager::take_orphans() {
  {
    std::lock_guard lock(mutex_);
    if (!take_over_ || stopping_ || static_cast<int>(queue_.size()) >= options_.max_queued) return;
  }
  std::vector<storage::JobRow> taken;
  if (const auto ids = leases_.take_orphans(2); !ids.empty()) {
    auto c = db_.acquire();
    for (const auto& id : ids)
      if (auto row = storage::get_job(*c, id)) taken.push_back(std::move(*row));
  }
  for (auto& row : taken) {
    std::cerr << "asr-server: taking over job " << row.id << std::endl;
    auto job = std::make_shared<Job>();
    job->row = std::move(row);
    requeue(*job);
    if (!persist(job->row)) continue;
    std::lock_guard lock(mutex_);
    active_.emplace(job->row.id, job);
    queue_.push_back(job);
    changed(job);
  }
  cv_.notify_all();
}

// (mutex_ held)
void JobManager::wake_remote_watchers() {
  std::vector<std::function<void()>> wakes;
  for (auto it = watchers_.begin(); it != watchers_.end();) {
    if (active_.contains(it->first)) {
      ++it;
      continue;
    }
    for (auto& [key, wake] : it->second) wakes.push_back(std::move(wake));
    it = watchers_.erase(it);
  }
  for (auto& wake : wakes) wake();  // each posts to its stream; never blocks
}

}  // namespace asr::server
