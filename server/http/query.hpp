#pragma once
// Typed query parameters, read one way for every route: a flag is true|false (or 1|0), an
// integer is decimal within a range; anything else is a 422 naming the parameter.
#include "server/http/http_server.hpp"

namespace asr::server {

bool query_flag(const HttpRequest& req, const char* key, bool fallback);
int query_int(const HttpRequest& req, const char* key, int fallback, int min, int max);

}  // namespace asr::server
