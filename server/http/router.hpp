#pragma once
// Method + path-template routing ("/v1/scene-categories/{name}/demonstrations/{id}").
// The template string doubles as the route label of the metrics.
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "server/http/http_server.hpp"

namespace asr::server {

using PathParams = std::map<std::string, std::string>;
using RouteHandler = std::function<HttpResponse(const HttpRequest&, const PathParams&)>;

struct Route {
  std::string method;
  std::string pattern;
  std::vector<std::string> segments;
  RouteHandler handler;
  std::size_t body_limit;
  std::vector<std::string> query;                         // the query parameters it takes
  std::vector<std::string> media = {"application/json"};  // what it answers with
  // If-Match is checked and the write done in one database transaction (exactly one of two
  // racing writers with the same ETag wins). Off for routes whose handler waits for work on
  // other threads that writes to the database (a session's step).
  bool atomic_precondition = true;

  Route& with_query(std::initializer_list<const char*> names) {
    query.assign(names.begin(), names.end());
    return *this;
  }
  Route& with_media(std::initializer_list<const char*> types) {
    media.assign(types.begin(), types.end());
    return *this;
  }
  Route& precondition_outside_transaction() {
    atomic_precondition = false;
    return *this;
  }
};

struct RouteMatch {
  enum class Kind { Found, NotFound, MethodNotAllowed } kind = Kind::NotFound;
  const Route* route = nullptr;
  PathParams params;
  std::vector<std::string> allowed;  // for MethodNotAllowed
};

class Router {
 public:
  // The route, for with_query / with_media (references stay valid).
  Route& add(const std::string& method, const std::string& pattern, RouteHandler handler,
             std::size_t body_limit = 1u << 20);
  // The route registered as (method, pattern); throws std::logic_error if there is none.
  Route& route(const std::string& method, const std::string& pattern);
  RouteMatch match(const std::string& method, const std::string& path) const;
  // The body limit of the route a request would reach; small for unknown routes.
  std::size_t body_limit(const std::string& method, const std::string& path) const;

 private:
  std::deque<Route> routes_;
};

// Whether an Accept header takes one of `media` (no header, */*, type/*, the type itself; a
// range with q=0 refuses).
bool accepts(const std::string& accept, const std::vector<std::string>& media);

// Runs the route of `req`: 404 and 405 (with Allow) problems for requests no route takes, 400
// for a query parameter the route does not take, 406 for an Accept it cannot answer, a thrown
// error as its problem. `label` (optional) receives the route pattern or "unmatched".
HttpResponse dispatch(const Router& router, const HttpRequest& req, std::string* label = nullptr);

}  // namespace asr::server
