#include "codec/timestamp.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>

namespace asr::codec {

std::string utc_timestamp() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto millis =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char ts[40];
  std::strftime(ts, sizeof ts, "%Y-%m-%dT%H:%M:%S", &tm);
  char stamp[48];
  std::snprintf(stamp, sizeof stamp, "%s.%03dZ", ts, static_cast<int>(millis));
  return stamp;
}

}  // namespace asr::codec
