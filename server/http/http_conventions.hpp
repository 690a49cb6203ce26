#pragma once
// The HTTP conventions every route follows (docs/API.md "Conventions"): request ids, strong
// ETags with If-None-Match / If-Match, Idempotency-Key replays, CORS, and the access log line.
#include <string>

#include "server/http/http_server.hpp"

namespace asr::server {

// The client's X-Request-Id if it is a sane token (≤ 64 of [A-Za-z0-9._-]), else a new one.
std::string request_id_of(const HttpRequest& req);

// A strong ETag of a representation: a quoted 64-bit FNV-1a hash of its bytes.
std::string strong_etag(const std::string& body);
// Whether an If-Match / If-None-Match value (a list of entity tags, or "*") names `etag`.
// Weak tags (W/"…") never match (strong comparison).
bool etag_listed(const std::string& header, const std::string& etag);

// What identifies a request for Idempotency-Key: its media type, query and body.
std::string request_fingerprint(const HttpRequest& req);

// The health routes (/livez, /readyz, /metrics): answered on the io threads, never behind work.
bool answered_inline(const std::string& method, const std::string& path);
// Which deadline a route's work runs under: the compute routes (recognize, predict,
// next-best-view, invalidate, model learning) get --compute-deadline, imports --import-deadline.
enum class RouteDeadline { None, Compute, Import };
RouteDeadline route_deadline(const std::string& method, const std::string& path);

std::string access_log_line(const HttpRequest& req, const HttpResponse& res,
                            const std::string& request_id, double ms);

}  // namespace asr::server
