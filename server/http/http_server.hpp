#pragma once
// A generic HTTP/1.1 server on Boost.Beast that knows nothing of ASR: one io_context on N
// threads, a strand per connection, a separate worker pool that runs the handler (compute
// and SQLite), per-route body limits, an 8 KB header limit, a read deadline, streamed
// (chunked) responses that wait on the io threads, and a graceful drain on stop.
#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stop_token>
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
  // Requested when the request's compute deadline passes, its client leaves or the server stops.
  std::stop_token stop;
  std::chrono::milliseconds deadline{0};  // the route's compute deadline (0 = none)
  std::chrono::steady_clock::time_point received = std::chrono::steady_clock::now();

  std::string header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    return it == headers.end() ? std::string() : it->second;
  }
  const std::string* query_param(const std::string& key) const {
    auto it = query.find(key);
    return it == query.end() ? nullptr : &it->second;
  }
};

// A response body produced over time (server-sent events). After the header (and the
// response's `body`, if any) the connection asks for the next piece whenever the previous one
// is written; a source with nothing to say yet keeps `wake` and calls it, from any thread, when
// it may have. No thread waits meanwhile: the connection only holds a timer for the heartbeat
// and a read that notices the client leaving.
class ResponseStream {
 public:
  virtual ~ResponseStream() = default;
  struct Piece {
    std::string data;
    bool last = false;  // the response ends after `data`
  };
  // Called on the server's stream thread, one call at a time per stream. nullopt = nothing yet;
  // `wake` replaces the one before.
  virtual std::optional<Piece> next(std::function<void()> wake) = 0;
  // The connection is gone or the server stops: drop the stored wake (called once, from the
  // connection's strand, possibly while `next` runs).
  virtual void closed() {}
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  bool close_connection = false;
  // Set: the body is `body` followed by the stream's pieces, sent chunked.
  std::shared_ptr<ResponseStream> stream;
  std::string heartbeat;  // sent when a stream said nothing for `heartbeat_interval`
  std::chrono::milliseconds heartbeat_interval{15000};
};

struct HttpServerOptions {
  std::string host = "127.0.0.1";
  unsigned short port = 8080;  // 0 = pick a free port
  int io_threads = 2;
  int worker_threads = 2;
  std::size_t header_limit = 8 * 1024;
  std::chrono::seconds read_timeout{30};
  std::chrono::seconds shutdown_grace{20};
  // A streamed response whose client takes longer than this to accept a piece is dropped; its
  // socket's send buffer is capped at `stream_send_buffer` bytes (a bounded backlog per client).
  std::chrono::milliseconds stream_write_timeout{30000};
  int stream_send_buffer = 64 * 1024;
  // Requests answered on the io thread that read them, never queued behind work (health checks).
  std::function<bool(const std::string& method, const std::string& path)> answer_inline;
  // Requests waiting for a worker beyond this are refused with 503 and Retry-After.
  std::size_t max_queued = 256;
  // Open connections at most (0 = no limit). Beyond, a new connection closes the oldest one
  // that waits for a request, or is answered 503 and closed.
  int max_connections = 0;
  // The compute deadline of a request (method, path); 0 = none. Its stop token is requested then.
  std::function<std::chrono::milliseconds(const std::string& method, const std::string& path)>
      compute_deadline;
  // After the shutdown grace, running requests are asked to stop; if they have not after this
  // long, the process exits anyway.
  std::chrono::milliseconds hard_stop{5000};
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
  // With handle_signals, SIGTERM and SIGINT mean stop() from here on: one that arrives before
  // run() (while the caller still prepares, say) stops the server as soon as it runs.
  unsigned short start(bool handle_signals = false);
  // Blocks until the server has stopped (after stop() or a handled signal).
  void run();
  // Graceful stop: stop accepting, answer new requests with 503, let in-flight requests
  // finish (up to the grace period), then ask them to stop (their stop tokens) and stop; run()
  // exits the process if they have not finished `hard_stop` later. Thread-safe, idempotent.
  void stop();
  bool draining() const;

  struct Counters {
    long long streams_open = 0;
    long long streams_dropped = 0;  // clients that did not keep up (write deadline)
    long long connections_open = 0;
    long long connections_refused = 0;  // answered 503 at the connection limit
    long long connections_evicted = 0;  // waiting connections closed to make room
    long long queued = 0;               // requests waiting for a worker now
    long long rejected = 0;             // refused with 503 because the queue was full
    long long dequeued = 0;             // requests that waited for a worker (and then ran)
    double queue_seconds = 0.0;         // their total wait
    double queue_seconds_max = 0.0;
  };
  Counters counters() const;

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
