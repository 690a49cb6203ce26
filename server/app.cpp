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

App::App(storage::Database& db, int session_threads) : db_(db), sessions_(*this, session_threads) {
  register_system_routes(*this);
  register_catalog_routes(*this);
  register_import_routes(*this);
  register_ism_routes(*this);
  register_nbv_routes(*this);
  register_session_routes(*this);
}

HttpResponse App::handle(const HttpRequest& req) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string label;
  HttpResponse res = dispatch(router_, req, &label);
  if (req.method == "HEAD") res.body.clear();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  metrics_.observe(label, req.method, res.status, seconds);
  return res;
}

}  // namespace asr::server
