#include "server/http/router.hpp"

#include "engine/common/error.hpp"

#include <algorithm>
#include <stdexcept>

#include "server/http/auth.hpp"
#include "server/http/problem.hpp"

namespace asr::server {

namespace {
std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> out;
  std::size_t start = 1;
  if (path.empty() || path[0] != '/') return {"\x01invalid"};
  while (start <= path.size()) {
    auto slash = path.find('/', start);
    if (slash == std::string::npos) slash = path.size();
    out.push_back(path.substr(start, slash - start));
    start = slash + 1;
  }
  return out;
}

bool segments_match(const std::vector<std::string>& pattern, const std::vector<std::string>& path,
                    PathParams* params) {
  if (pattern.size() != path.size()) return false;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    const auto& p = pattern[i];
    if (p.size() > 2 && p.front() == '{' && p.back() == '}') {
      if (path[i].empty()) return false;
      if (params) (*params)[p.substr(1, p.size() - 2)] = path[i];
    } else if (p != path[i]) {
      return false;
    }
  }
  return true;
}
}  // namespace

Route& Router::add(const std::string& method, const std::string& pattern, RouteHandler handler,
                   std::size_t body_limit) {
  Route& r = routes_.emplace_back();
  r.method = method;
  r.pattern = pattern;
  r.segments = split_path(pattern);
  r.handler = std::move(handler);
  r.body_limit = body_limit;
  return r;
}

Route& Router::route(const std::string& method, const std::string& pattern) {
  for (auto& r : routes_) {
    if (r.method == method && r.pattern == pattern) return r;
  }
  throw std::logic_error("no route " + method + " " + pattern);
}

bool accepts(const std::string& accept, const std::vector<std::string>& media) {
  if (accept.find_first_not_of(" \t") == std::string::npos) return true;
  std::size_t start = 0;
  while (start <= accept.size()) {
    auto comma = accept.find(',', start);
    if (comma == std::string::npos) comma = accept.size();
    std::string range = accept.substr(start, comma - start);
    start = comma + 1;
    const auto semi = range.find(';');
    std::string params = semi == std::string::npos ? "" : range.substr(semi);
    range = range.substr(0, semi);
    range.erase(0, range.find_first_not_of(" \t"));
    range.erase(range.find_last_not_of(" \t") + 1);
    for (auto& ch : range) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    params.erase(std::remove(params.begin(), params.end(), ' '), params.end());
    if (const auto q = params.find(";q="); q != std::string::npos) {
      double weight = 1.0;
      try {
        weight = std::stod(params.substr(q + 3));
      } catch (const std::exception&) {
      }
      if (weight <= 0.0) continue;  // explicitly not acceptable
    }
    if (range == "*/*") return true;
    for (const auto& m : media) {
      if (range == m) return true;
      if (range.size() > 2 && range.ends_with("/*") &&
          m.starts_with(range.substr(0, range.size() - 1)))
        return true;
    }
  }
  return false;
}

RouteMatch Router::match(const std::string& method, const std::string& path) const {
  RouteMatch m;
  const auto segs = split_path(path);
  for (const auto& r : routes_) {
    PathParams params;
    if (!segments_match(r.segments, segs, &params)) continue;
    if (r.method == method || (method == "HEAD" && r.method == "GET")) {
      m.kind = RouteMatch::Kind::Found;
      m.route = &r;
      m.params = std::move(params);
      return m;
    }
    m.allowed.push_back(r.method);
  }
  m.kind = m.allowed.empty() ? RouteMatch::Kind::NotFound : RouteMatch::Kind::MethodNotAllowed;
  return m;
}

std::size_t Router::body_limit(const std::string& method, const std::string& path) const {
  const auto segs = split_path(path);
  for (const auto& r : routes_) {
    if (r.method == method && segments_match(r.segments, segs, nullptr)) return r.body_limit;
  }
  return 64 * 1024;
}

HttpResponse dispatch(const Router& router, const HttpRequest& req, std::string* label) {
  const auto m = router.match(req.method, req.path);
  if (label) *label = "unmatched";
  if (m.kind == RouteMatch::Kind::NotFound)
    return problem(404, "no resource at '" + req.path + "'", "", req.path);
  if (m.kind == RouteMatch::Kind::MethodNotAllowed) {
    HttpResponse res =
        problem(405, req.method + " is not allowed on '" + req.path + "'", "", req.path);
    std::string allow;
    for (const auto& a : m.allowed) allow += (allow.empty() ? "" : ", ") + a;
    res.headers.emplace_back("Allow", allow);
    return res;
  }
  if (label) *label = m.route->pattern;
  for (const auto& [key, value] : req.query) {
    if (key == "access_token" && takes_access_token(req.method, req.path))
      continue;  // the API token of an event stream (server/auth)
    if (std::find(m.route->query.begin(), m.route->query.end(), key) == m.route->query.end()) {
      std::string known;
      for (const auto& q : m.route->query) known += (known.empty() ? "" : ", ") + q;
      return problem(
          400,
          "unknown query parameter '" + key + "'" +
              (known.empty() ? " (this route takes none)" : " (it takes: " + known + ")"),
          key, req.path);
    }
  }
  if (!accepts(req.header("accept"), m.route->media)) {
    std::string offered;
    for (const auto& t : m.route->media) offered += (offered.empty() ? "" : ", ") + t;
    return problem(406, "this resource is available as " + offered, "Accept", req.path);
  }
  try {
    return m.route->handler(req, m.params);
  } catch (const asr::Cancelled&) {
    return cancelled_problem(req);
  } catch (...) {
    return problem_from_current_exception(req.path);
  }
}

}  // namespace asr::server
