#include "server/router.hpp"

#include "server/problem.hpp"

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

void Router::add(const std::string& method, const std::string& pattern, RouteHandler handler,
                 std::size_t body_limit) {
  routes_.push_back(Route{method, pattern, split_path(pattern), std::move(handler), body_limit});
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
  try {
    return m.route->handler(req, m.params);
  } catch (...) {
    return problem_from_current_exception(req.path);
  }
}

}  // namespace asr::server
