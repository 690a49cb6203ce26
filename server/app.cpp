#include "server/app.hpp"

#include <chrono>

#include "server/problem.hpp"

namespace asr::server {

HttpResponse json_response(int status, const json& body) {
  HttpResponse r;
  r.status = status;
  r.content_type = "application/json";
  r.body = body.dump(-1, ' ', false, json::error_handler_t::replace);
  return r;
}

HttpResponse no_content() {
  HttpResponse r;
  r.status = 204;
  r.content_type = "application/json";
  return r;
}

App::App(storage::Database& db) : db_(db) {
  register_system_routes(*this);
  register_catalog_routes(*this);
  register_import_routes(*this);
  register_ism_routes(*this);
  register_nbv_routes(*this);
  register_session_routes(*this);
}

HttpResponse App::handle(const HttpRequest& req) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto m = router_.match(req.method, req.path);
  std::string label = "unmatched";
  HttpResponse res;
  if (m.kind == RouteMatch::Kind::NotFound) {
    res = problem(404, "no resource at '" + req.path + "'", "", req.path);
  } else if (m.kind == RouteMatch::Kind::MethodNotAllowed) {
    res = problem(405, req.method + " is not allowed on '" + req.path + "'", "", req.path);
    std::string allow;
    for (const auto& a : m.allowed) allow += (allow.empty() ? "" : ", ") + a;
    res.headers.emplace_back("Allow", allow);
  } else {
    label = m.route->pattern;
    try {
      res = m.route->handler(req, m.params);
    } catch (...) {
      res = problem_from_current_exception(req.path);
    }
  }
  if (req.method == "HEAD") res.body.clear();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  metrics_.observe(label, req.method, res.status, seconds);
  return res;
}

}  // namespace asr::server
