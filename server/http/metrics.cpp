#include "server/http/metrics.hpp"

#include <sstream>

namespace asr::server {

namespace {
std::string escape_label(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}
// The method as a label: one of the methods the API knows, or "other" (a client may send any
// token as a method; each one must not become a series of its own).
std::string method_label(const std::string& method) {
  for (const char* known : {"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"}) {
    if (method == known) return method;
  }
  return "other";
}
}  // namespace

void Metrics::observe(const std::string& route, const std::string& raw_method, int status,
                      double seconds) {
  const std::string method = method_label(raw_method);
  if (status < 100 || status > 599) status = 0;
  std::lock_guard lock(mutex_);
  ++requests_[{route, method, status}];
  auto& h = latency_[{route, method}];
  ++h.count;
  h.sum += seconds;
  for (std::size_t i = 0; i < kBuckets.size(); ++i) {
    if (seconds <= kBuckets[i]) ++h.buckets[i];
  }
}

std::string Metrics::render() const {
  std::lock_guard lock(mutex_);
  std::ostringstream o;
  o << "# HELP asr_http_requests_total HTTP requests by route template, method and status.\n"
    << "# TYPE asr_http_requests_total counter\n";
  for (const auto& [key, n] : requests_) {
    const auto& [route, method, status] = key;
    o << "asr_http_requests_total{route=\"" << escape_label(route) << "\",method=\"" << method
      << "\",status=\"" << status << "\"} " << n << "\n";
  }
  o << "# HELP asr_http_request_duration_seconds Time from request parsed to response ready.\n"
    << "# TYPE asr_http_request_duration_seconds histogram\n";
  for (const auto& [key, h] : latency_) {
    const std::string labels =
        "route=\"" + escape_label(key.first) + "\",method=\"" + key.second + "\"";
    for (std::size_t i = 0; i < kBuckets.size(); ++i) {
      o << "asr_http_request_duration_seconds_bucket{" << labels << ",le=\"" << kBuckets[i]
        << "\"} " << h.buckets[i] << "\n";
    }
    o << "asr_http_request_duration_seconds_bucket{" << labels << ",le=\"+Inf\"} " << h.count
      << "\n";
    o << "asr_http_request_duration_seconds_sum{" << labels << "} " << h.sum << "\n";
    o << "asr_http_request_duration_seconds_count{" << labels << "} " << h.count << "\n";
  }
  return o.str();
}

}  // namespace asr::server
