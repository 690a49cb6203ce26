#pragma once
// A generic HTTP/1.1 server on Boost.Beast that knows nothing of ASR: one io_context on N
// threads, a strand per connection, a separate worker pool that runs the handler (compute
// and SQLite), per-route body limits, an 8 KB header limit, a read deadline and a graceful
// drain on stop.
#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace asr::server {

struct HttpRequest {
  std::string method;                             // "GET", "POST", ...
  std::string target;                             // raw request target
  std::string path;                               // percent-decoded path without the query
  std::multimap<std::string, std::string> query;  // decoded query parameters
  std::map<std::string, std::string> headers;     // lower-case names
  std::string body;

  std::string header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    return it == headers.end() ? std::string() : it->second;
  }
  const std::string* query_param(const std::string& key) const {
    auto it = query.find(key);
    return it == query.end() ? nullptr : &it->second;
  }
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  bool close_connection = false;
};

struct HttpServerOptions {
  std::string host = "127.0.0.1";
  unsigned short port = 8080;  // 0 = pick a free port
  int io_threads = 2;
  int worker_threads = 2;
  std::size_t header_limit = 8 * 1024;
  std::chrono::seconds read_timeout{30};
  std::chrono::seconds shutdown_grace{20};
  // Largest body accepted for a request (method, path); larger requests get 413.
  std::function<std::size_t(const std::string& method, const std::string& path)> body_limit;
  // Response sent for a request the server refuses before the handler (413, 431, 503, 400).
  std::function<HttpResponse(int status, const std::string& detail)> error_response;
};

class HttpServer {
 public:
  using Handler = std::function<HttpResponse(const HttpRequest&)>;

  HttpServer(HttpServerOptions options, Handler handler);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts accepting; returns the bound port. Throws std::runtime_error on failure.
  unsigned short start();
  // Blocks until the server has stopped (after stop() or SIGTERM/SIGINT when handle_signals).
  void run(bool handle_signals);
  // Graceful stop: stop accepting, answer new requests with 503, let in-flight requests
  // finish (up to the grace period), then stop. Thread-safe, idempotent.
  void stop();
  bool draining() const;

  struct Impl;  // defined in http_server.cpp (connections reach it)

 private:
  std::unique_ptr<Impl> impl_;
};

// The current time as an HTTP date (IMF-fixdate, "Tue, 15 Dec 2026 21:00:00 GMT").
std::string http_date();

// Percent-encoding of a path segment or query value (everything but A-Z a-z 0-9 - _ . ~).
std::string percent_encode(const std::string& s);

// Percent-decoding of a path or query component ('+' is a space only in queries).
std::string percent_decode(const std::string& s, bool plus_is_space);

}  // namespace asr::server
