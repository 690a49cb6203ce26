#include "server/http/problem.hpp"

#include <chrono>
#include <sstream>

#include <iostream>
#include <nlohmann/json.hpp>

#include "engine/common/error.hpp"
#include "server/http/http_conventions.hpp"

namespace asr::server {

namespace {
struct Kind {
  const char* slug;
  const char* title;
};
Kind kind_for(int status) {
  switch (status) {
    case 400:
      return {"malformed-request", "Malformed request"};
    case 401:
      return {"unauthorized", "Authentication required"};
    case 403:
      return {"forbidden", "Forbidden"};
    case 404:
      return {"not-found", "Not found"};
    case 405:
      return {"method-not-allowed", "Method not allowed"};
    case 406:
      return {"not-acceptable", "Not acceptable"};
    case 408:
      return {"request-timeout", "Request timeout"};
    case 409:
      return {"conflict", "Conflict"};
    case 412:
      return {"precondition-failed", "Precondition failed"};
    case 413:
      return {"payload-too-large", "Payload too large"};
    case 415:
      return {"unsupported-media-type", "Unsupported media type"};
    case 422:
      return {"invalid-field", "Invalid field"};
    case 429:
      return {"too-many-requests", "Too many requests"};
    case 431:
      return {"headers-too-large", "Request header fields too large"};
    case 502:
      return {"bad-gateway", "The robot did not answer as it should"};
    case 503:
      return {"unavailable", "Service unavailable"};
    case 507:
      return {"insufficient-storage", "Insufficient storage"};
    case 500:
      return {"internal-error", "Internal server error"};
    default:
      return {status >= 500 ? "server-error" : "client-error",
              status >= 500 ? "Server error" : "Client error"};
  }
}
}  // namespace

HttpResponse problem(int status, const std::string& detail, const std::string& pointer,
                     const std::string& instance) {
  const Kind k = kind_for(status);
  nlohmann::json j = {{"type", std::string("urn:asr:problem:") + k.slug},
                      {"title", k.title},
                      {"status", status},
                      {"detail", detail}};
  if (!pointer.empty()) j["pointer"] = pointer;
  if (!instance.empty()) j["instance"] = instance;
  HttpResponse r;
  r.status = status;
  r.content_type = "application/problem+json";
  r.body = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  return r;
}

HttpResponse cancelled_problem(const HttpRequest& req) {
  const auto elapsed = std::chrono::steady_clock::now() - req.received;
  HttpResponse r;
  if (req.deadline.count() > 0 && elapsed >= req.deadline) {
    const double s = static_cast<double>(req.deadline.count()) / 1000.0;
    std::ostringstream limit;
    limit << s;
    const bool import = route_deadline(req.method, req.path) == RouteDeadline::Import;
    r = problem(503,
                import
                    ? "the import exceeded the import deadline of " + limit.str() +
                          " s and was stopped, nothing stored; split the file or raise "
                          "--import-deadline"
                    : "the computation exceeded this route's compute deadline of " + limit.str() +
                          " s and was stopped; send less work (fewer objects, predictions or "
                          "samples) or raise --compute-deadline",
                "", req.path);
  } else {
    r = problem(503, "the computation was stopped: the server is shutting down", "", req.path);
  }
  r.headers.emplace_back("Retry-After", "1");
  return r;
}

HttpResponse problem_from_current_exception(const std::string& instance) {
  try {
    throw;
  } catch (const HttpError& e) {
    return problem(e.status(), e.detail(), e.pointer(), instance);
  } catch (const InvalidArgument& e) {
    return problem(422, e.what(), e.pointer(), instance);
  } catch (const TooManyRunning& e) {
    HttpResponse r = problem(429, e.what(), "", instance);
    r.headers.emplace_back("Retry-After", "5");
    return r;
  } catch (const RobotUnavailable& e) {
    return problem(502, e.what(), "", instance);
  } catch (const Unavailable& e) {
    HttpResponse r = problem(503, e.what(), "", instance);
    r.headers.emplace_back("Retry-After", "1");
    return r;
  } catch (const NotFound& e) {
    return problem(404, e.what(), "", instance);
  } catch (const Conflict& e) {
    return problem(409, e.what(), "", instance);
  } catch (const StorageError& e) {
    if (e.kind() == StorageError::Kind::Full)
      return problem(507, "the database is full", "", instance);
    if (e.kind() == StorageError::Kind::Busy)
      return problem(503, "the database is busy; retry", "", instance);
    std::cerr << "asr-server: storage error: " << e.what() << std::endl;
    return problem(500, "storage error", "", instance);
  } catch (const std::exception& e) {
    std::cerr << "asr-server: internal error at " << instance << ": " << e.what() << std::endl;
    return problem(500, "internal error", "", instance);
  }
}

}  // namespace asr::server
