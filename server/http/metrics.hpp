#pragma once
// Prometheus text exposition of request counts and latency histograms per route.
#include <array>
#include <map>
#include <mutex>
#include <string>
#include <tuple>

namespace asr::server {

// Every label value comes from a bounded set: route templates (or "unmatched", "/ui"), the
// methods of the API (others count as "other") and status codes.
class Metrics {
 public:
  void observe(const std::string& route, const std::string& method, int status, double seconds);
  std::string render() const;

 private:
  static constexpr std::array<double, 12> kBuckets = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025,
                                                      0.05,   0.1,   0.25,   0.5,   1.0,  5.0};
  struct Histogram {
    std::array<unsigned long long, kBuckets.size()> buckets{};
    unsigned long long count = 0;
    double sum = 0.0;
  };
  mutable std::mutex mutex_;
  std::map<std::tuple<std::string, std::string, int>, unsigned long long> requests_;
  std::map<std::pair<std::string, std::string>, Histogram> latency_;
};

}  // namespace asr::server
