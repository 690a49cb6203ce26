#include "server/http/http_conventions.hpp"

#include "codec/timestamp.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <nlohmann/json.hpp>
#include <random>

namespace asr::server {

namespace {

std::uint64_t fnv1a(const std::string& s, std::uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace

std::string request_id_of(const HttpRequest& req) {
  const std::string given = req.header("x-request-id");
  bool sane = !given.empty() && given.size() <= 64;
  for (char c : given)
    sane =
        sane && (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-');
  if (sane) return given;
  static std::atomic<std::uint64_t> counter{0};
  static const std::uint64_t process = std::random_device{}();
  return hex64(fnv1a(std::to_string(counter.fetch_add(1)), process)).substr(0, 16);
}

std::string strong_etag(const std::string& body) {
  return "\"" + hex64(fnv1a(body)) + "\"";
}

bool etag_listed(const std::string& header, const std::string& etag) {
  std::size_t start = 0;
  while (start < header.size()) {
    auto comma = header.find(',', start);
    if (comma == std::string::npos) comma = header.size();
    std::string tag = header.substr(start, comma - start);
    start = comma + 1;
    tag.erase(0, tag.find_first_not_of(" \t"));
    tag.erase(tag.find_last_not_of(" \t") + 1);
    if (tag == "*" || tag == etag) return true;
  }
  return false;
}

std::string request_fingerprint(const HttpRequest& req) {
  std::string query;
  for (const auto& [k, v] : req.query) query += k + "=" + v + "&";
  return hex64(fnv1a(req.body, fnv1a(query, fnv1a(req.header("content-type")))));
}

// The target with the value of every query parameter that decodes to access_token replaced
// (however its name is spelled: access%5Ftoken too): tokens do not go into logs.
std::string redacted_target(const std::string& target) {
  const auto q = target.find('?');
  if (q == std::string::npos) return target;
  std::string out = target.substr(0, q + 1);
  std::size_t start = q + 1;
  while (start <= target.size()) {
    auto amp = target.find('&', start);
    if (amp == std::string::npos) amp = target.size();
    const std::string part = target.substr(start, amp - start);
    const auto eq = part.find('=');
    const std::string key = part.substr(0, eq);
    out += percent_decode(key, true) == "access_token" ? key + "=REDACTED" : part;
    if (amp < target.size()) out += '&';
    start = amp + 1;
  }
  return out;
}

std::string access_log_line(const HttpRequest& req, const HttpResponse& res,
                            const std::string& request_id, double ms) {
  nlohmann::json line = {{"ts", codec::utc_timestamp()},
                         {"request_id", request_id},
                         {"method", req.method},
                         {"target", redacted_target(req.target)},
                         {"status", res.status},
                         {"bytes", res.body.size()},
                         {"ms", static_cast<double>(static_cast<long long>(ms * 1000)) / 1000.0}};
  return line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

bool answered_inline(const std::string& method, const std::string& path) {
  return (method == "GET" || method == "HEAD") &&
         (path == "/livez" || path == "/readyz" || path == "/metrics");
}

RouteDeadline route_deadline(const std::string& method, const std::string& path) {
  if (method != "POST" && method != "PUT") return RouteDeadline::None;
  if (path == "/v1/imports") return RouteDeadline::Import;
  if (path == "/v1/recognize" || path == "/v1/predict" || path == "/v1/next-best-view" ||
      path == "/v1/next-best-view/invalidate")
    return RouteDeadline::Compute;
  const std::string prefix = "/v1/scene-categories/", suffix = "/model";
  const bool learning = path.size() > prefix.size() + suffix.size() && path.rfind(prefix, 0) == 0 &&
                        path.compare(path.size() - suffix.size(), suffix.size(), suffix) == 0;
  return learning ? RouteDeadline::Compute : RouteDeadline::None;
}

}  // namespace asr::server
