#include "server/api/app.hpp"

#include "server/api/event_stream.hpp"
#include "server/api/session_record.hpp"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>

#include "server/http/http_conventions.hpp"
#include "server/http/problem.hpp"
#include "storage/idempotency_store.hpp"

namespace asr::server {

namespace {
std::string prepare_import_dir(const storage::Database& db) {
  namespace fs = std::filesystem;
  const std::string& db_path = db.path();
  const fs::path dir =
      db_path == ":memory:" || db_path.empty() || db.dialect() != storage::Dialect::Sqlite
          ? fs::temp_directory_path() / ("asr-imports-" + std::to_string(::getpid()))
          : fs::path(db_path + ".imports");
  std::error_code ec;
  fs::create_directories(dir, ec);
  for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator();
       it.increment(ec)) {
    if (it->path().filename().string().rfind("asr-import-", 0) == 0) fs::remove(it->path(), ec);
  }
  return dir.string();
}
}  // namespace

HttpResponse event_stream_response(App& app, std::shared_ptr<ResponseStream> stream) {
  HttpResponse r;
  r.content_type = "text/event-stream";
  r.headers.emplace_back("Cache-Control", "no-cache");
  r.headers.emplace_back("X-Accel-Buffering", "no");
  r.body = "retry: 1000\n\n";
  r.stream = std::move(stream);
  r.heartbeat = ": heartbeat\n\n";
  r.heartbeat_interval = app.options().sse_heartbeat;
  return r;
}

App::App(storage::Database& db, AppOptions options)
    : db_(db),
      options_(std::move(options)),
      web_(options_.web_root),
      sessions_(db, recognizers_, options_.sessions, session_codec(sse_event)),
      jobs_(
          db_, [this](const JobContext& ctx) { return run_job(*this, ctx); },
          [](std::exception_ptr e, const std::string& instance) {
            try {
              std::rethrow_exception(std::move(e));
            } catch (...) {
              return problem_from_current_exception(instance).body;
            }
          },
          JobOptions{
              .max_queued = options_.max_queued_jobs,
              .fleet = {sessions_.leases().instance_id(), sessions_.leases().lease_seconds()}}) {
  import_dir_ = prepare_import_dir(db_);
  register_system_routes(*this);
  register_catalog_routes(*this);
  register_import_routes(*this);
  register_ism_routes(*this);
  register_nbv_routes(*this);
  register_session_routes(*this);
  register_job_routes(*this);
}

HttpResponse App::handle(const HttpRequest& req) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string request_id = request_id_of(req);
  std::string label = "unmatched";
  HttpResponse res = route(req, &label);
  decorate(req, request_id, res);
  if (req.method == "HEAD") {
    res.body.clear();
    res.stream.reset();
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  metrics_.observe(label, req.method, res.status, seconds);
  if (options_.access_log)
    options_.access_log(access_log_line(req, res, request_id, seconds * 1e3));
  return res;
}

HttpResponse App::route(const HttpRequest& req, std::string* label) {
  HttpResponse res = route_once(req, label);
  // A delete on a full disk: the space kept beside the database makes room for it, once.
  if (res.status == 507 && req.method == "DELETE" && db_.release_reserve()) {
    std::cerr << "asr-server: the disk is full; released the reserve beside the database for "
              << req.path << std::endl;
    res = route_once(req, label);
    if (res.status == 204) {
      try {
        db_.reclaim();
      } catch (const std::exception& e) {
        std::cerr << "asr-server: reclaiming space: " << e.what() << std::endl;
      }
    }
  }
  return res;
}

HttpResponse App::route_once(const HttpRequest& req, std::string* label) {
  if (req.method == "OPTIONS" && !options_.cors_origin.empty()) return preflight(req);
  if (auto refused = options_.auth.refuse(req, options_.metrics_need_token)) return *refused;
  if (req.path == "/ui" || req.path.rfind("/ui/", 0) == 0) {
    *label = "/ui";
    return viewer(req);
  }
  if (!req.header("if-match").empty() &&
      (req.method == "PUT" || req.method == "PATCH" || req.method == "DELETE"))
    return conditional(req, label);
  if (creates_with_key(req)) return idempotent(req, label);
  return dispatch(router_, req, label);
}

// The creating POSTs that take an Idempotency-Key: a session, an import, a scene category, a
// demonstration (a request sent again, a README block pasted twice, creates nothing twice).
bool App::creates_with_key(const HttpRequest& req) {
  if (req.method != "POST" || req.header("idempotency-key").empty()) return false;
  const std::string& p = req.path;
  const std::string categories = "/v1/scene-categories", demos = "/demonstrations";
  const bool demonstration = p.rfind(categories + "/", 0) == 0 && p.size() > demos.size() &&
                             p.compare(p.size() - demos.size(), demos.size(), demos) == 0 &&
                             p.find('/', categories.size() + 1) == p.size() - demos.size();
  return p == "/v1/sessions" || p == "/v1/imports" || p == categories || demonstration;
}

// CORS preflight: the methods the path takes and the headers clients send.
HttpResponse App::preflight(const HttpRequest& req) {
  const auto m = router_.match("OPTIONS", req.path);
  if (m.kind == RouteMatch::Kind::NotFound)
    return problem(404, "no resource at '" + req.path + "'", "", req.path);
  std::string methods;
  for (const auto& a : m.allowed) methods += (methods.empty() ? "" : ", ") + a;
  HttpResponse r = no_content();
  r.headers.emplace_back("Access-Control-Allow-Methods", methods);
  r.headers.emplace_back("Access-Control-Allow-Headers",
                         "Content-Type, Accept, If-Match, If-None-Match, Idempotency-Key, "
                         "X-Request-Id, Last-Event-ID");
  r.headers.emplace_back("Access-Control-Max-Age", "600");
  return r;
}

// The viewer: /ui and /ui/ are its page (which links its files absolutely), /ui/FILE its files.
HttpResponse App::viewer(const HttpRequest& req) {
  if (req.method != "GET" && req.method != "HEAD") {
    HttpResponse r = problem(405, "the viewer's files are only read (GET, HEAD)", "", req.path);
    r.headers.emplace_back("Allow", "GET, HEAD");
    return r;
  }
  if (web_.empty())
    return problem(404,
                   "the viewer is not installed: start the server with --web-root pointing at a "
                   "built viewer (the build puts one in bin/web)",
                   "", req.path);
  if (auto r = web_.serve(req.path.size() > 4 ? req.path.substr(4) : "")) return *r;
  return problem(404, "no viewer file at '" + req.path + "'", "", req.path);
}

// A write with If-Match: the check and the write in one transaction where the route allows it,
// so that of two writers holding the same ETag exactly one wins and the other gets 412.
HttpResponse App::conditional(const HttpRequest& req, std::string* label) {
  const auto m = router_.match(req.method, req.path);
  std::optional<storage::Database::WriteScope> scope;
  if (m.kind == RouteMatch::Kind::Found && m.route->atomic_precondition) scope.emplace(db_);
  if (auto refused = failed_precondition(req)) return *refused;
  HttpResponse res = dispatch(router_, req, label);
  if (scope && res.status >= 200 && res.status < 300) {
    try {
      scope->commit();
    } catch (...) {
      return problem_from_current_exception(req.path);
    }
  }
  return res;
}

// If-Match on a write: the resource's current representation must carry one of the tags.
std::optional<HttpResponse> App::failed_precondition(const HttpRequest& req) {
  const std::string if_match = req.header("if-match");
  HttpRequest get;
  get.method = "GET";
  get.path = req.path;
  get.target = req.path;
  const HttpResponse current = dispatch(router_, get);
  if (current.status == 200 && etag_listed(if_match, strong_etag(current.body)))
    return std::nullopt;
  return problem(412,
                 current.status == 200
                     ? "the resource has changed: its ETag is now " + strong_etag(current.body)
                     : "the resource does not exist, so If-Match cannot match",
                 "If-Match", req.path);
}

// The first answer again for a repeated Idempotency-Key; another request under the same key is
// a 422, the same key while its first request runs a 409 — on every server sharing the
// database: the key is claimed there before the request runs.
HttpResponse App::idempotent(const HttpRequest& req, std::string* label) {
  const std::string key = req.header("idempotency-key");
  if (key.size() > 200)
    return problem(400, "Idempotency-Key must be at most 200 characters", "Idempotency-Key",
                   req.path);
  const std::string route = req.method + " " + req.path;
  const std::string fingerprint = request_fingerprint(req);
  if (auto replayed = claim_idempotency_key(req, route, key, fingerprint)) {
    *label = req.path;  // the pattern: these routes have no parameters
    return *replayed;
  }
  struct Release {  // the claim, unless an answer replaced it
    storage::Database& db;
    const std::string &route, &key;
    bool stored = false;
    ~Release() {
      if (stored) return;
      try {
        auto c = db.acquire();
        storage::release_key(*c, route, key);
      } catch (const std::exception&) {
        // It goes stale and is claimed again later.
      }
    }
  } release{db_, route, key};
  HttpResponse res = dispatch(router_, req, label);
  if (res.status >= 200 && res.status < 300) {
    std::string location;
    for (const auto& [k, v] : res.headers) {
      if (k == "Location") location = v;
    }
    auto c = db_.acquire();
    storage::store_answer(*c, route, key,
                          {fingerprint, res.status, res.content_type, location, res.body});
    release.stored = true;
  }
  return res;
}

// The stored answer to replay (or the 409/422 refusal) for `key`, else nullopt with the key
// claimed for this request.
std::optional<HttpResponse> App::claim_idempotency_key(const HttpRequest& req,
                                                       const std::string& route,
                                                       const std::string& key,
                                                       const std::string& fingerprint) {
  constexpr double kStaleClaimSeconds = 600;  // a claim its server never ended
  auto c = db_.acquire();
  storage::Transaction tx(*c);
  if (storage::claim_key(*c, route, key, fingerprint, kStaleClaimSeconds)) {
    tx.commit();
    return std::nullopt;
  }
  const auto a = storage::get_stored_answer(*c, route, key);
  if (!a || a->status == 0)
    return problem(409, "a request with this Idempotency-Key is still in progress",
                   "Idempotency-Key", req.path);
  if (a->request_hash != fingerprint)
    return problem(422, "this Idempotency-Key was used for another request", "Idempotency-Key",
                   req.path);
  HttpResponse r;
  r.status = a->status;
  r.content_type = a->content_type;
  r.body = a->body;
  if (!a->location.empty()) r.headers.emplace_back("Location", a->location);
  r.headers.emplace_back("Idempotent-Replayed", "true");
  return r;
}

// Headers every answer gets: ETag (and 304 for a matching If-None-Match) on GETs, CORS, the
// request id.
void App::decorate(const HttpRequest& req, const std::string& request_id, HttpResponse& res) const {
  const bool get = req.method == "GET" || req.method == "HEAD";
  if (get && res.status == 200 && res.content_type != "text/event-stream") {
    const std::string etag = strong_etag(res.body);
    res.headers.emplace_back("ETag", etag);
    if (etag_listed(req.header("if-none-match"), etag)) {
      res.status = 304;
      res.body.clear();
    }
  }
  const std::string origin = req.header("origin");
  if (!options_.cors_origin.empty() && !origin.empty() &&
      (options_.cors_origin == "*" || options_.cors_origin == origin)) {
    res.headers.emplace_back("Access-Control-Allow-Origin",
                             options_.cors_origin == "*" ? "*" : origin);
    res.headers.emplace_back("Vary", "Origin");
    res.headers.emplace_back("Access-Control-Expose-Headers",
                             "ETag, Location, X-Request-Id, Idempotent-Replayed");
  }
  res.headers.emplace_back("X-Request-Id", request_id);
}

}  // namespace asr::server
