#pragma once
// Method + path-template routing ("/v1/scene-categories/{name}/demonstrations/{id}").
// The template string doubles as the route label of the metrics.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "server/http_server.hpp"

namespace asr::server {

using PathParams = std::map<std::string, std::string>;
using RouteHandler = std::function<HttpResponse(const HttpRequest&, const PathParams&)>;

struct Route {
  std::string method;
  std::string pattern;
  std::vector<std::string> segments;
  RouteHandler handler;
  std::size_t body_limit;
};

struct RouteMatch {
  enum class Kind { Found, NotFound, MethodNotAllowed } kind = Kind::NotFound;
  const Route* route = nullptr;
  PathParams params;
  std::vector<std::string> allowed;  // for MethodNotAllowed
};

class Router {
 public:
  void add(const std::string& method, const std::string& pattern, RouteHandler handler,
           std::size_t body_limit = 1u << 20);
  RouteMatch match(const std::string& method, const std::string& path) const;
  // The body limit of the route a request would reach; small for unknown routes.
  std::size_t body_limit(const std::string& method, const std::string& path) const;

 private:
  std::vector<Route> routes_;
};

// Runs the route of `req`: 404 and 405 (with Allow) problems for requests no route takes, a
// thrown error as its problem. `label` (optional) receives the route pattern or "unmatched".
HttpResponse dispatch(const Router& router, const HttpRequest& req, std::string* label = nullptr);

}  // namespace asr::server
