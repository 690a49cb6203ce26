#pragma once
// The ASR application behind the generic HTTP server: routes, error mapping, metrics.
#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "engine/common/executor.hpp"

#include "server/http/auth.hpp"
#include "server/http/http_server.hpp"
#include "server/http/json_io.hpp"
#include "server/http/metrics.hpp"
#include "server/http/router.hpp"
#include "server/http/static_files.hpp"
#include "server/service/compute_service.hpp"
#include "server/service/cost_grid_cache.hpp"
#include "server/service/job_manager.hpp"
#include "server/service/recognizer_cache.hpp"
#include "server/service/session_manager.hpp"
#include "storage/database.hpp"

namespace asr::server {

// Body limits per route family.
constexpr std::size_t kDefaultBodyLimit = 1u << 20;  // 1 MiB
constexpr std::size_t kDemonstrationBodyLimit = 64u << 20;
constexpr std::size_t kEnvironmentBodyLimit = 16u << 20;
// Threads of the shared compute pool: more than 4 did not make a next-best-view faster on the
// bench (bench_nbv, docs/PERFORMANCE.md), and requests run side by side besides.
constexpr std::size_t kMaxComputeThreads = 4;
constexpr std::size_t kImportBodyLimit = 64u << 20;

struct AppOptions {
  std::string cors_origin;                             // "" = no CORS; "*" or one origin
  std::function<void(const std::string&)> access_log;  // one JSON line per request; null = off
  std::chrono::milliseconds sse_heartbeat{15000};      // a comment on a quiet event stream
  int max_event_streams = 1000;     // held-open event streams at once (503 beyond)
  int max_queued_jobs = 16;         // background jobs waiting to run (429 beyond)
  SessionLimits sessions;           // how many sessions are kept and run
  std::string web_root;             // the viewer's files ("" = no /ui)
  Authenticator auth;               // no tokens: every request is let through
  bool metrics_need_token = false;  // /metrics needs a read token too
};

class App {
 public:
  explicit App(storage::Database& db, AppOptions options = {});
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  HttpResponse handle(const HttpRequest& req);
  std::size_t body_limit(const std::string& method, const std::string& path) const {
    return router_.body_limit(method, path);
  }
  void set_draining(bool d) { draining_.store(d); }
  bool draining() const { return draining_.load(); }

  Router& router() { return router_; }
  Metrics& metrics() { return metrics_; }
  RecognizerCache& recognizers() { return recognizers_; }
  ComputeService& compute() { return compute_; }
  CostGridCache& cost_grids() { return cost_grids_; }
  // The threads a request's parallel loops (next-best-view candidates) borrow, shared by all.
  Executor& compute_pool() { return compute_pool_; }
  SessionManager& sessions() { return sessions_; }
  JobManager& jobs() { return jobs_; }
  storage::Database& db() { return db_; }
  const AppOptions& options() const { return options_; }
  // Where uploads wait while they are imported: `<database>.imports/`, emptied at start (what
  // is there belongs to an import that a crash interrupted).
  const std::string& import_dir() const { return import_dir_; }
  int event_streams() const { return event_streams_.load(); }
  // The HTTP server's own counters, for /metrics (set once the server exists).
  void set_http_counters(std::function<HttpServer::Counters()> f) { http_counters_ = std::move(f); }
  const std::function<HttpServer::Counters()>& http_counters() const { return http_counters_; }
  std::atomic<int>& event_stream_counter() { return event_streams_; }

 private:
  // The stages of handle() (docs/API.md "Conventions").
  HttpResponse route(const HttpRequest& req, std::string* label);
  HttpResponse route_once(const HttpRequest& req, std::string* label);
  HttpResponse preflight(const HttpRequest& req);
  HttpResponse viewer(const HttpRequest& req);  // /ui and its files
  HttpResponse conditional(const HttpRequest& req, std::string* label);
  std::optional<HttpResponse> failed_precondition(const HttpRequest& req);
  HttpResponse idempotent(const HttpRequest& req, std::string* label);
  std::optional<HttpResponse> claim_idempotency_key(const HttpRequest& req,
                                                    const std::string& route,
                                                    const std::string& key,
                                                    const std::string& fingerprint);
  static bool creates_with_key(const HttpRequest& req);
  void decorate(const HttpRequest& req, const std::string& request_id, HttpResponse& res) const;

  storage::Database& db_;
  AppOptions options_;
  Router router_;
  StaticFiles web_;
  Metrics metrics_;
  RecognizerCache recognizers_;
  ComputeService compute_{db_, recognizers_};
  CostGridCache cost_grids_;
  ThreadPool compute_pool_{
      std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, kMaxComputeThreads)};
  SessionManager sessions_;
  JobManager jobs_;  // last: its running job stops first
  std::atomic<bool> draining_{false};
  std::atomic<int> event_streams_{0};
  std::string import_dir_;
  std::function<HttpServer::Counters()> http_counters_;
};

// A held-open text/event-stream response of `stream` (a retry hint first, heartbeats when quiet).
HttpResponse event_stream_response(App& app, std::shared_ptr<ResponseStream> stream);

// Route registration, one function per handler file.
void register_system_routes(App& app);
void register_catalog_routes(App& app);
void register_import_routes(App& app);
void register_ism_routes(App& app);
void register_nbv_routes(App& app);
void register_session_routes(App& app);
void register_job_routes(App& app);

// A background job's work, by its kind (handlers_jobs.cpp).
json run_job(App& app, const JobContext& ctx);
// POST …/model with a trainer that runs as a job: 202 and the job (handlers_jobs.cpp).
HttpResponse queue_learning(App& app, const std::string& category, const json& body);

}  // namespace asr::server
