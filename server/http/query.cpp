#include "server/http/query.hpp"

#include <charconv>
#include <string>

#include "engine/common/error.hpp"

namespace asr::server {

bool query_flag(const HttpRequest& req, const char* key, bool fallback) {
  const auto* v = req.query_param(key);
  if (!v) return fallback;
  if (*v == "true" || *v == "1") return true;
  if (*v == "false" || *v == "0") return false;
  throw InvalidArgument(key, "must be true or false");
}

std::optional<int> decimal_int(const std::string& text, int min, int max) {
  int n = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, n);
  if (text.empty() || ec != std::errc() || p != end || n < min || n > max) return std::nullopt;
  return n;
}

int query_int(const HttpRequest& req, const char* key, int fallback, int min, int max) {
  const auto* v = req.query_param(key);
  if (!v) return fallback;
  if (const auto n = decimal_int(*v, min, max)) return *n;
  throw InvalidArgument(key,
                        "must be an integer in " + std::to_string(min) + "…" + std::to_string(max));
}

}  // namespace asr::server
