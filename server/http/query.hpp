#pragma once
// Typed query parameters, read one way for every route: a flag is true|false (or 1|0), an
// integer is decimal within a range; anything else is a 422 naming the parameter.
#include <optional>
#include <string>

#include "server/http/http_server.hpp"

namespace asr::server {

// `text` as a decimal integer in min…max, else nullopt (no sign but '-', no spaces, no hex).
std::optional<int> decimal_int(const std::string& text, int min, int max);

bool query_flag(const HttpRequest& req, const char* key, bool fallback);
int query_int(const HttpRequest& req, const char* key, int fallback, int min, int max);

}  // namespace asr::server
