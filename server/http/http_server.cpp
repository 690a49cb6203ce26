#include "server/http/http_server.hpp"

#include <malloc.h>
#include <unistd.h>
#include <array>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <cerrno>
#include <condition_variable>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

namespace asr::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

std::string percent_decode(const std::string& s, bool plus_is_space) {
  std::string out;
  out.reserve(s.size());
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && hex(s[i + 1]) >= 0 && hex(s[i + 2]) >= 0) {
      out += static_cast<char>(hex(s[i + 1]) * 16 + hex(s[i + 2]));
      i += 2;
    } else if (plus_is_space && s[i] == '+') {
      out += ' ';
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string percent_encode(const std::string& s) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

std::string http_date() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%a, %d %b %Y %H:%M:%S GMT", &tm);
  return buf;
}

namespace {
std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

// Header fields that may appear once: a second one is ambiguous (which one does a proxy or the
// application act on?), so the request is refused. Others are lists (RFC 9110 §5.3) and are
// joined with ", ".
bool singleton_field(const std::string& lower_name) {
  for (const char* f :
       {"authorization", "content-type", "content-length", "host", "idempotency-key",
        "last-event-id", "x-request-id", "origin", "transfer-encoding", "expect"}) {
    if (lower_name == f) return true;
  }
  return false;
}

// Why the header of a request is refused before its body is read, or "".
template <class Header>
std::string header_problem(const Header& h) {
  std::map<std::string, int> seen;
  for (const auto& f : h) {
    const std::string name = lower(f.name_string());
    if (++seen[name] > 1 && singleton_field(name))
      return "the header " + std::string(f.name_string()) + " appears more than once";
  }
  // Only the chunked coding is understood: any other (or a list) would frame the body in a way
  // this server and a proxy in front of it could read differently.
  const auto te = h.find(boost::beast::http::field::transfer_encoding);
  if (te != h.end()) {
    std::string v = lower(te->value());
    v.erase(0, v.find_first_not_of(" \t"));
    v.erase(v.find_last_not_of(" \t") + 1);
    if (v != "chunked")
      return "Transfer-Encoding '" + v.substr(0, 40) + "' is not supported (only chunked)";
    if (h.find(boost::beast::http::field::content_length) != h.end())
      return "a request may not have both Content-Length and Transfer-Encoding";
  }
  return "";
}

void split_target(const std::string& target, HttpRequest& r) {
  const auto q = target.find('?');
  r.path = percent_decode(target.substr(0, q), false);
  if (q == std::string::npos) return;
  const std::string query = target.substr(q + 1);
  std::size_t start = 0;
  while (start <= query.size()) {
    auto amp = query.find('&', start);
    if (amp == std::string::npos) amp = query.size();
    const std::string part = query.substr(start, amp - start);
    if (!part.empty()) {
      const auto eq = part.find('=');
      r.query.emplace(percent_decode(part.substr(0, eq), true),
                      eq == std::string::npos ? "" : percent_decode(part.substr(eq + 1), true));
    }
    start = amp + 1;
  }
}
}  // namespace

namespace {
class Connection;
}  // namespace

struct HttpServer::Impl {
  HttpServerOptions opt;
  Handler handler;
  // What a connection touches when it dies comes before the io_context: connections still
  // waiting in it when the server is destroyed die with it, and find these alive.
  std::atomic<int> in_flight{0};
  // Open connections, and those waiting for a request header, oldest first: at the connection
  // limit (or out of descriptors) a new connection takes the place of the oldest waiting one.
  std::atomic<int> connections{0};
  std::atomic<long long> connections_refused{0}, connections_evicted{0};
  std::mutex idle_mutex;
  std::map<std::uint64_t, std::weak_ptr<Connection>> idle;
  std::uint64_t next_idle = 0;
  net::io_context ioc;
  // Held-open responses (event streams) do their I/O here, on a thread of their own.
  net::io_context stream_ioc;
  net::executor_work_guard<net::io_context::executor_type> stream_work{stream_ioc.get_executor()};
  // The acceptor and its retry timer are used from one strand: an accept completing on one io
  // thread while the drain closes the acceptor on another would be concurrent use of one object.
  net::strand<net::io_context::executor_type> accept_strand{net::make_strand(ioc)};
  tcp::acceptor acceptor{accept_strand};
  net::signal_set signals{ioc};
  net::steady_timer drain_timer{ioc};
  std::chrono::steady_clock::time_point drain_deadline;
  std::atomic<bool> draining{false};
  net::thread_pool workers;
  net::thread_pool stream_pool{1};  // streamed responses' sources produce their pieces here
  // Streamed responses end early on stop: one action per open stream.
  std::mutex stream_mutex;
  std::map<std::uint64_t, std::function<void()>> stream_enders;
  std::uint64_t next_stream = 0;
  std::atomic<long long> streams_dropped{0};
  // The worker queue.
  std::atomic<long long> queued{0}, rejected{0};
  std::mutex queue_mutex;
  long long dequeued = 0;
  double queue_seconds = 0.0, queue_seconds_max = 0.0;
  // Running requests' stop sources: requested when the shutdown grace has passed.
  std::map<std::uint64_t, std::shared_ptr<std::stop_source>> running;
  std::uint64_t next_running = 0;
  std::atomic<bool> cancelling{false};
  std::chrono::steady_clock::time_point cancel_deadline;
  std::uint64_t add_running(std::shared_ptr<std::stop_source> s) {
    std::lock_guard lock(queue_mutex);
    if (cancelling) s->request_stop();
    running.emplace(++next_running, std::move(s));
    return next_running;
  }
  void remove_running(std::uint64_t id) {
    std::lock_guard lock(queue_mutex);
    running.erase(id);
  }
  void cancel_running() {
    std::lock_guard lock(queue_mutex);
    cancelling = true;
    for (auto& [id, s] : running) s->request_stop();
  }

  void record_wait(double seconds) {
    std::lock_guard lock(queue_mutex);
    ++dequeued;
    queue_seconds += seconds;
    queue_seconds_max = std::max(queue_seconds_max, seconds);
  }

  std::uint64_t add_stream(std::function<void()> ender) {
    std::lock_guard lock(stream_mutex);
    stream_enders.emplace(++next_stream, std::move(ender));
    return next_stream;
  }
  void remove_stream(std::uint64_t id) {
    std::lock_guard lock(stream_mutex);
    stream_enders.erase(id);
  }

  net::steady_timer accept_timer{accept_strand};
  std::uint64_t mark_idle(std::weak_ptr<Connection> c) {
    std::lock_guard lock(idle_mutex);
    idle.emplace(++next_idle, std::move(c));
    return next_idle;
  }
  void unmark_idle(std::uint64_t key) {
    if (key == 0) return;
    std::lock_guard lock(idle_mutex);
    idle.erase(key);
  }
  bool evict_idle();
  void admit(tcp::socket socket);
  void accept_failed(const beast::error_code& ec);

  Impl(HttpServerOptions o, Handler h)
      : opt(std::move(o)), handler(std::move(h)), workers(std::max(1, opt.worker_threads)) {}
  ~Impl() {
    ioc.stop();
    stream_ioc.stop();
    workers.join();
    stream_pool.join();
  }

  HttpResponse refusal(int status, const std::string& detail) {
    HttpResponse r;
    if (opt.error_response) {
      r = opt.error_response(status, detail);
    } else {
      r.status = status;
      r.content_type = "text/plain";
      r.body = detail;
    }
    r.close_connection = true;
    return r;
  }

  void do_accept();
  void begin_stop();
  void poll_drain();
};

namespace {

// After a request or response this large, the heap's free pages go back to the system: a
// large upload's parse leaves hundreds of MB free in the allocator otherwise.
constexpr std::size_t kLargeExchangeBytes = 8u << 20;
void return_free_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(tcp::socket&& socket, HttpServer::Impl& srv) : srv_(srv) {
    stream_.emplace(std::move(socket));
    srv_.connections.fetch_add(1);
  }
  ~Connection() {
    release();
    srv_.unmark_idle(idle_key_);
    srv_.connections.fetch_sub(1);
  }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void start() {
    net::dispatch(stream().get_executor(),
                  beast::bind_front_handler(&Connection::read_header, shared_from_this()));
  }
  // Answers `status` at once and closes (the connection limit is reached).
  void refuse(int status, const std::string& detail) {
    net::dispatch(stream().get_executor(), [self = shared_from_this(), status, detail] {
      self->write(self->srv_.refusal(status, detail), 11, false);
    });
  }
  // Makes room for a new connection: this one waits for a request and is closed.
  void evict() {
    net::post(stream().get_executor(), [self = shared_from_this()] {
      beast::error_code ignored;
      self->stream().socket().close(ignored);
    });
  }

 private:
  // One read at a time on a socket: a read that must start while the read that watched the
  // last request is still pending (cancelled by job_done, its completion not run yet) starts
  // from that completion instead. Every operation of a connection runs on its strand.
  using Step = void (Connection::*)();
  bool defer_while_watching(Step next) {
    if (!watching_) return false;
    after_watch_ = next;
    return true;
  }

  // The read deadline of a request, header and body together. Our own timer rather than the
  // stream's expiry (which closes the socket), so that a client that stalls part-way through a
  // request can still be told 408; an idle connection is closed without a word.
  void arm_read_deadline() {
    if (!read_timer_) read_timer_.emplace(stream().get_executor());
    reading_request_ = true;
    read_expired_ = false;
    read_timer_->expires_after(srv_.opt.read_timeout);
    read_timer_->async_wait([weak = weak_from_this()](beast::error_code ec) {
      auto self = weak.lock();
      if (ec || !self || !self->reading_request_) return;
      self->read_expired_ = true;
      beast::error_code ignored;
      self->stream().socket().cancel(ignored);  // the read ends with operation_aborted
    });
  }
  void disarm_read_deadline() {
    reading_request_ = false;
    if (read_timer_) read_timer_->cancel();
  }
  // The answer to a read that ended at the deadline: 408 if part of a request had arrived.
  void on_read_deadline(bool partial) {
    if (!partial) return close();
    write(srv_.refusal(408, "the request was not received within the read deadline (" +
                                std::to_string(srv_.opt.read_timeout.count()) + " s)"),
          version_, false);
  }

  void read_header() {
    if (defer_while_watching(&Connection::read_header)) return;
    if (idle_key_ == 0) idle_key_ = srv_.mark_idle(weak_from_this());
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(srv_.opt.header_limit));
    parser_->body_limit(std::numeric_limits<std::uint64_t>::max());  // checked after the header
    stream().expires_never();
    arm_read_deadline();
    http::async_read_header(stream(), buffer_, *parser_,
                            beast::bind_front_handler(&Connection::on_header, shared_from_this()));
  }

  void on_header(beast::error_code ec, std::size_t) {
    srv_.unmark_idle(std::exchange(idle_key_, 0));
    if (ec) disarm_read_deadline();
    if (ec == net::error::operation_aborted && read_expired_)
      return on_read_deadline(parser_->got_some() || buffer_.size() > 0);
    if (ec == http::error::end_of_stream || ec == net::error::eof) return close();
    if (ec == http::error::header_limit) {
      return write(srv_.refusal(431, "request headers are larger than 8 KB"), 11, false);
    }
    if (ec == beast::error::timeout || ec == net::error::operation_aborted ||
        ec == net::error::connection_reset) {
      return close();
    }
    if (ec) return write(srv_.refusal(400, "malformed HTTP request: " + ec.message()), 11, false);
    if (srv_.draining.load()) {
      return write(srv_.refusal(503, "the server is shutting down"), parser_->get().version(),
                   false);
    }
    // From its header on, a request counts as in flight: a drain lets it finish.
    srv_.in_flight.fetch_add(1);
    counted_ = true;
    const auto& req = parser_->get();
    version_ = req.version();
    if (const std::string bad = header_problem(req); !bad.empty())
      return write(srv_.refusal(400, bad), version_, false);
    std::string target(req.target());
    HttpRequest probe;
    split_target(target, probe);
    const std::string method(req.method_string());
    const std::size_t limit =
        srv_.opt.body_limit ? srv_.opt.body_limit(method, probe.path) : (1u << 20);
    const auto length = parser_->content_length();
    if (length && *length > limit) {
      return write(srv_.refusal(413, "request body of " + std::to_string(*length) +
                                         " bytes exceeds the limit of " + std::to_string(limit) +
                                         " bytes for this route"),
                   version_, false);
    }
    parser_->body_limit(limit);
    if (beast::iequals(req[http::field::expect], "100-continue")) {
      auto cont =
          std::make_shared<http::response<http::empty_body>>(http::status::continue_, version_);
      http::async_write(stream(), *cont,
                        [self = shared_from_this(), cont](beast::error_code wec, std::size_t) {
                          if (wec) return self->close();
                          self->read_body();
                        });
      return;
    }
    read_body();
  }

  void read_body() {
    http::async_read(stream(), buffer_, *parser_,
                     beast::bind_front_handler(&Connection::on_body, shared_from_this()));
  }

  void on_body(beast::error_code ec, std::size_t) {
    disarm_read_deadline();
    if (ec == net::error::operation_aborted && read_expired_) return on_read_deadline(true);
    if (ec == http::error::body_limit) {
      return write(srv_.refusal(413, "request body exceeds the limit for this route"), version_,
                   false);
    }
    if (ec == http::error::end_of_stream || ec == net::error::eof ||
        ec == net::error::connection_reset || ec == net::error::operation_aborted) {
      return close();
    }
    if (ec)
      return write(srv_.refusal(400, "malformed HTTP request: " + ec.message()), version_, false);
    auto msg = parser_->release();
    HttpRequest r;
    r.method = std::string(msg.method_string());
    r.target = std::string(msg.target());
    split_target(r.target, r);
    for (const auto& f : msg) {
      auto [it, added] = r.headers.emplace(lower(f.name_string()), std::string(f.value()));
      if (!added) it->second += ", " + std::string(f.value());  // a list field (header_problem)
    }
    r.body = std::move(msg.body());
    const bool keep_alive = msg.keep_alive();
    stream().expires_never();
    if (srv_.opt.answer_inline && srv_.opt.answer_inline(r.method, r.path))
      return write(handle(r), version_, keep_alive);
    if (srv_.queued.load() >= static_cast<long long>(srv_.opt.max_queued)) {
      srv_.rejected.fetch_add(1);
      HttpResponse busy =
          srv_.refusal(503, "the server is busy: " + std::to_string(srv_.opt.max_queued) +
                                " requests are waiting for a worker; retry after a second");
      busy.headers.emplace_back("Retry-After", "1");
      return write(std::move(busy), version_, keep_alive);
    }
    run_on_worker(std::move(r), keep_alive);
  }

  // The request on the worker pool, with its stop token requested at its compute deadline, when
  // the client leaves (a read while it runs) or when the server gives up waiting at shutdown.
  void run_on_worker(HttpRequest r, bool keep_alive) {
    auto stop = std::make_shared<std::stop_source>();
    auto gone = std::make_shared<std::atomic<bool>>(false);
    r.stop = stop->get_token();
    r.deadline = srv_.opt.compute_deadline ? srv_.opt.compute_deadline(r.method, r.path)
                                           : std::chrono::milliseconds(0);
    const std::uint64_t running = srv_.add_running(stop);
    if (r.deadline.count() > 0) {
      deadline_timer_.emplace(stream().get_executor());
      deadline_timer_->expires_after(r.deadline);
      deadline_timer_->async_wait([stop](beast::error_code ec) {
        if (!ec) stop->request_stop();
      });
    }
    job_running_ = true;
    watch_request(stop, gone);
    srv_.queued.fetch_add(1);
    const auto queued_at = std::chrono::steady_clock::now();
    net::post(srv_.workers, [self = shared_from_this(), r = std::move(r), keep_alive, queued_at,
                             running, gone]() mutable {
      self->srv_.queued.fetch_sub(1);
      self->srv_.record_wait(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - queued_at).count());
      // A client that left while its request waited is not answered: the work is not done.
      std::optional<HttpResponse> out;
      if (!gone->load()) out = self->handle(r);
      self->srv_.remove_running(running);
      if (out && r.body.size() + out->body.size() > kLargeExchangeBytes) return_free_memory();
      net::post(self->stream().get_executor(), [self, out = std::move(out), keep_alive]() mutable {
        self->job_done();
        if (!out) return self->close();
        self->write(std::move(*out), self->version_, keep_alive);
      });
    });
  }

  // While the handler runs: a read that notices the client leaving. Bytes that arrive (a
  // pipelined request) stay in the buffer for the next parse.
  void watch_request(const std::shared_ptr<std::stop_source>& stop,
                     const std::shared_ptr<std::atomic<bool>>& gone) {
    watching_ = true;
    stream().async_read_some(buffer_.prepare(4096), [self = shared_from_this(), stop, gone](
                                                        beast::error_code ec, std::size_t n) {
      self->buffer_.commit(n);
      self->watching_ = false;
      if (ec && ec != net::error::operation_aborted) {
        gone->store(true);  // the client left
        stop->request_stop();
      }
      if (!ec && self->job_running_ && self->buffer_.size() < (64u << 10))
        return self->watch_request(stop, gone);
      if (const Step next = std::exchange(self->after_watch_, nullptr)) ((*self).*next)();
    });
  }

  void job_done() {
    job_running_ = false;
    if (deadline_timer_) deadline_timer_->cancel();
    beast::error_code ec;
    if (watching_) stream().socket().cancel(ec);  // the watch read ends; the response follows
  }

  // The handler's answer; an escaping error is logged and answered 500.
  HttpResponse handle(const HttpRequest& r) {
    try {
      return srv_.handler(r);
    } catch (const std::exception& e) {
      std::cerr << "asr-server: unhandled error for " << r.method << " " << r.path << ": "
                << e.what() << std::endl;
      return srv_.refusal(500, "internal error");
    }
  }

  // The request leaves the in-flight count once its response is written, so that a drain
  // waits for the bytes to leave, not only for the handler.
  void write(HttpResponse out, unsigned version, bool keep_alive) {
    disarm_read_deadline();
    if (out.stream) return start_stream(std::move(out), version);
    auto res = std::make_shared<http::response<http::string_body>>(
        static_cast<http::status>(out.status), version);
    res->set(http::field::server, "asr-server");
    res->set(http::field::date, http_date());
    if (out.status == 204 || out.status == 304) {
      out.body.clear();  // no content: no body headers
    } else {
      res->set(http::field::content_type, out.content_type);
    }
    for (const auto& [k, v] : out.headers) res->set(k, v);
    res->body() = std::move(out.body);
    const bool close_after = out.close_connection || !keep_alive || srv_.draining.load();
    res->keep_alive(!close_after);
    res->prepare_payload();
    // A client that stalled is not waited for long to take its 408.
    stream().expires_after(out.status == 408 ? std::chrono::seconds(2) : srv_.opt.read_timeout);
    http::async_write(
        stream(), *res,
        [self = shared_from_this(), res, close_after](beast::error_code ec, std::size_t) {
          self->release();
          if (ec || close_after) return self->close();
          self->read_header();
        });
  }

  // A streamed response: the header, then chunks as the source has them, then the connection
  // closes (a stream is the last response on its connection).
  void start_stream(HttpResponse out, unsigned version) {
    streamed_ = std::move(out);
    version_ = version;
    move_to_stream_context();
  }

  // A held-open response leaves the io threads that read requests (and answer health checks):
  // its socket moves to the stream io_context, on a strand of its own there. What a thousand
  // streams write then never queues before a request's read.
  void move_to_stream_context() {
    if (defer_while_watching(&Connection::move_to_stream_context)) return;
    beast::error_code ec;
    const auto protocol = stream().socket().local_endpoint(ec).protocol();
    const auto fd = ec ? -1 : stream().socket().release(ec);
    if (ec || fd < 0) return end_stream(false);
    stream_.emplace(net::make_strand(srv_.stream_ioc));
    stream().socket().assign(protocol, fd, ec);
    if (ec) {
      ::close(fd);
      return end_stream(false);
    }
    net::dispatch(stream().get_executor(),
                  beast::bind_front_handler(&Connection::begin_stream, shared_from_this()));
  }

  void begin_stream() {
    HttpResponse out = std::move(streamed_);
    const unsigned version = version_;
    source_ = std::move(out.stream);
    heartbeat_ = std::move(out.heartbeat);
    heartbeat_interval_ = out.heartbeat_interval;
    heartbeat_timer_.emplace(stream().get_executor());
    beast::error_code ignored;
    stream().socket().set_option(net::socket_base::send_buffer_size(srv_.opt.stream_send_buffer),
                                 ignored);
    auto res = std::make_shared<http::response<http::empty_body>>(
        static_cast<http::status>(out.status), version);
    res->set(http::field::server, "asr-server");
    res->set(http::field::date, http_date());
    res->set(http::field::content_type, out.content_type);
    for (const auto& [k, v] : out.headers) res->set(k, v);
    res->keep_alive(false);
    res->chunked(true);
    auto sr = std::make_shared<http::response_serializer<http::empty_body>>(*res);
    std::weak_ptr<Connection> weak = weak_from_this();
    stream_id_ = srv_.add_stream([weak] {
      if (auto self = weak.lock())
        net::post(self->stream().get_executor(), [self] { self->end_soon(); });
    });
    stream().expires_after(srv_.opt.stream_write_timeout);
    http::async_write_header(stream(), *sr,
                             [self = shared_from_this(), res, sr, body = std::move(out.body)](
                                 beast::error_code ec, std::size_t) mutable {
                               self->stream().expires_never();
                               if (ec) return self->end_stream(ec == beast::error::timeout);
                               self->watch_client();
                               if (body.empty()) return self->pump();
                               self->write_piece(std::move(body), false);
                             });
  }

  // Asks the source for the next piece on the stream pool (its work, e.g. a database read, stays
  // off the io threads), then writes it or waits for a wake or the heartbeat.
  void pump() {
    if (ended_) return;
    if (end_requested_) return write_piece("", true);
    fetching_ = true;
    woken_ = false;
    std::weak_ptr<Connection> weak = weak_from_this();
    net::post(srv_.stream_pool, [self = shared_from_this(), weak] {
      auto piece = self->source_->next([weak] {
        if (auto c = weak.lock()) net::post(c->stream().get_executor(), [c] { c->on_wake(); });
      });
      net::post(self->stream().get_executor(),
                [self, piece = std::move(piece)]() mutable { self->on_piece(std::move(piece)); });
    });
  }

  void on_piece(std::optional<ResponseStream::Piece> piece) {
    fetching_ = false;
    if (ended_) return;
    if (piece && (piece->last || !piece->data.empty()))
      return write_piece(std::move(piece->data), piece->last);
    if (woken_ || end_requested_) return pump();  // news came while the source looked
    waiting_ = true;
    heartbeat_timer_->expires_after(heartbeat_interval_);
    heartbeat_timer_->async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec || !self->waiting_ || self->ended_) return;
      self->waiting_ = false;
      self->write_piece(self->heartbeat_, false);
    });
  }

  void on_wake() {
    if (fetching_) woken_ = true;
    if (!waiting_ || ended_) return;
    waiting_ = false;
    heartbeat_timer_->cancel();
    pump();
  }

  // The server stops: the stream ends after the piece being written.
  void end_soon() {
    end_requested_ = true;
    on_wake();
  }

  void write_piece(std::string data, bool last) {
    static const char* hex = "0123456789abcdef";
    std::string size;
    for (std::size_t n = data.size(); n > 0; n >>= 4) size.insert(size.begin(), hex[n & 15]);
    chunk_.clear();
    if (!data.empty()) chunk_ = size + "\r\n" + data + "\r\n";
    if (last) chunk_ += "0\r\n\r\n";
    stream().expires_after(srv_.opt.stream_write_timeout);
    writing_ = true;
    net::async_write(stream(), net::buffer(chunk_),
                     [self = shared_from_this(), last](beast::error_code ec, std::size_t) {
                       self->writing_ = false;
                       self->stream().expires_never();
                       if (ec || last) return self->end_stream(ec == beast::error::timeout);
                       self->pump();
                     });
  }

  // A read while streaming notices the client leaving (its bytes are ignored). A write in
  // progress finishes the stream itself (its deadline tells a slow client from a gone one).
  void watch_client() {
    if (defer_while_watching(&Connection::watch_client)) return;
    stream().async_read_some(net::buffer(probe_),
                             [self = shared_from_this()](beast::error_code ec, std::size_t) {
                               if (ec && self->writing_) return;
                               if (ec) return self->end_stream(false);
                               self->watch_client();
                             });
  }

  void end_stream(bool dropped) {
    if (ended_) return;
    ended_ = true;
    if (dropped) srv_.streams_dropped.fetch_add(1);
    if (heartbeat_timer_) heartbeat_timer_->cancel();
    source_->closed();
    srv_.remove_stream(stream_id_);
    release();
    beast::error_code ec;
    stream().socket().shutdown(tcp::socket::shutdown_both, ec);
    stream().socket().close(ec);
  }

  // Lingering close: stop sending, then read and discard what the client still sends (e.g.
  // the rest of a body refused with 413) for a short while, so that the client reads our
  // response instead of a connection reset.
  void release() {
    if (counted_) srv_.in_flight.fetch_sub(1);
    counted_ = false;
  }

  void close() {
    release();
    beast::error_code ec;
    stream().socket().shutdown(tcp::socket::shutdown_send, ec);
    if (ec) {
      stream().socket().close(ec);
      return;
    }
    stream().expires_after(std::chrono::seconds(2));
    drain_.resize(64 * 1024);
    discard();
  }

  void discard() {
    if (defer_while_watching(&Connection::discard)) return;
    stream().async_read_some(net::buffer(drain_),
                             [self = shared_from_this()](beast::error_code ec, std::size_t n) {
                               self->discarded_ += n;
                               if (ec || self->discarded_ > (256u << 20)) {
                                 beast::error_code ignored;
                                 self->stream().socket().close(ignored);
                                 return;
                               }
                               self->discard();
                             });
  }

  // The connection's socket: first on the io threads that read requests, for a held-open
  // response on the stream io_context (move_to_stream_context).
  std::optional<beast::tcp_stream> stream_;
  beast::tcp_stream& stream() { return *stream_; }
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  HttpServer::Impl& srv_;
  unsigned version_ = 11;
  bool counted_ = false;
  std::vector<char> drain_;
  std::size_t discarded_ = 0;
  // Streaming state (strand only).
  HttpResponse streamed_;  // the response while its connection moves to the stream context
  std::shared_ptr<ResponseStream> source_;
  std::string heartbeat_;
  std::chrono::milliseconds heartbeat_interval_{15000};
  std::optional<net::steady_timer> heartbeat_timer_;
  std::uint64_t stream_id_ = 0;
  std::string chunk_;
  std::array<char, 512> probe_{};
  bool waiting_ = false, writing_ = false, fetching_ = false, woken_ = false;
  // A request on the worker pool (strand only).
  std::optional<net::steady_timer> deadline_timer_;
  std::optional<net::steady_timer> read_timer_;  // the read deadline of a request
  bool reading_request_ = false, read_expired_ = false;
  std::uint64_t idle_key_ = 0;  // while waiting for a request header
  bool job_running_ = false, watching_ = false;
  Step after_watch_ = nullptr;  // the read that waits for the watch read to return
  bool ended_ = false, end_requested_ = false;
};

}  // namespace

void HttpServer::Impl::do_accept() {
  acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
    if (!acceptor.is_open()) return;
    if (ec) return accept_failed(ec);
    admit(std::move(socket));
    do_accept();
  });
}

bool HttpServer::Impl::evict_idle() {
  std::shared_ptr<Connection> oldest;
  {
    std::lock_guard lock(idle_mutex);
    while (!idle.empty() && !oldest) {
      oldest = idle.begin()->second.lock();
      idle.erase(idle.begin());
    }
  }
  if (!oldest) return false;
  connections_evicted.fetch_add(1);
  oldest->evict();
  return true;
}

void HttpServer::Impl::admit(tcp::socket socket) {
  auto c = std::make_shared<Connection>(std::move(socket), *this);
  if (opt.max_connections > 0 && connections.load() > opt.max_connections && !evict_idle()) {
    connections_refused.fetch_add(1);
    return c->refuse(503, "the server holds its limit of " + std::to_string(opt.max_connections) +
                              " connections (--max-connections); retry later");
  }
  c->start();
}

// Out of descriptors (or kernel buffers): a waiting connection makes room, else accepting
// pauses a moment. Accepting again at once would spin on the same error.
void HttpServer::Impl::accept_failed(const beast::error_code& ec) {
  const bool exhausted = ec == net::error::no_descriptors || ec == net::error::no_buffer_space ||
                         ec == net::error::no_memory || ec.value() == ENFILE;
  std::chrono::milliseconds pause(0);
  if (exhausted)
    pause = evict_idle() ? std::chrono::milliseconds(5) : std::chrono::milliseconds(50);
  if (pause.count() == 0) return do_accept();  // the peer gave up first (aborted, reset)
  accept_timer.expires_after(pause);
  accept_timer.async_wait([this](beast::error_code wait) {
    if (!wait && acceptor.is_open()) do_accept();
  });
}

void HttpServer::Impl::begin_stop() {
  if (draining.exchange(true)) return;
  std::vector<std::function<void()>> enders;
  {
    std::lock_guard lock(stream_mutex);
    for (const auto& [id, end] : stream_enders) enders.push_back(end);
  }
  for (const auto& end : enders) end();
  net::post(accept_strand, [this] {
    beast::error_code ec;
    acceptor.close(ec);
    accept_timer.cancel();
    drain_deadline = std::chrono::steady_clock::now() + opt.shutdown_grace;
    poll_drain();
  });
}

void HttpServer::Impl::poll_drain() {
  const auto now = std::chrono::steady_clock::now();
  if (in_flight.load() == 0 || (cancelling && now >= cancel_deadline)) {
    ioc.stop();
    return;
  }
  if (!cancelling && now >= drain_deadline) {
    // The grace is over: the running requests are asked to stop (their answers still go out).
    cancel_deadline = now + std::chrono::milliseconds(500);
    cancel_running();
  }
  drain_timer.expires_after(std::chrono::milliseconds(20));
  drain_timer.async_wait([this](beast::error_code) { poll_drain(); });
}

HttpServer::HttpServer(HttpServerOptions options, Handler handler)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(handler))) {}

HttpServer::~HttpServer() = default;

unsigned short HttpServer::start(bool handle_signals) {
  auto& im = *impl_;
  beast::error_code ec;
  const auto address = net::ip::make_address(im.opt.host, ec);
  if (ec) throw std::runtime_error("invalid host address '" + im.opt.host + "'");
  const tcp::endpoint ep(address, im.opt.port);
  im.acceptor.open(ep.protocol(), ec);
  if (!ec) im.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) im.acceptor.bind(ep, ec);
  if (!ec) im.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error("cannot listen on " + im.opt.host + ":" + std::to_string(im.opt.port) +
                             ": " + ec.message());
  }
  im.do_accept();
  if (handle_signals) {
    im.signals.add(SIGTERM);
    im.signals.add(SIGINT);
    im.signals.async_wait([this](beast::error_code wait, int) {
      if (!wait) stop();
    });
  }
  return im.acceptor.local_endpoint().port();
}

void HttpServer::run() {
  auto& im = *impl_;
  std::vector<std::thread> threads;
  for (int i = 1; i < std::max(1, im.opt.io_threads); ++i) {
    threads.emplace_back([&im] { im.ioc.run(); });
  }
  std::thread streams([&im] { im.stream_ioc.run(); });
  im.ioc.run();
  for (auto& t : threads) t.join();
  im.stream_work.reset();
  im.stream_ioc.stop();
  streams.join();
  // Requests asked to stop get `hard_stop` to return; then the process exits without them (the
  // database is consistent at every commit; a session continues from its last persisted step).
  std::mutex m;
  std::condition_variable cv;
  bool joined = false;
  std::thread watchdog([&] {
    std::unique_lock lock(m);
    if (cv.wait_for(lock, im.opt.hard_stop, [&] { return joined; })) return;
    std::cerr << "asr-server: requests still running after the shutdown grace; exiting"
              << std::endl;
    std::_Exit(0);
  });
  im.cancel_running();
  im.workers.join();
  im.stream_pool.join();
  {
    std::lock_guard lock(m);
    joined = true;
  }
  cv.notify_all();
  watchdog.join();
}

void HttpServer::stop() {
  impl_->begin_stop();
}

bool HttpServer::draining() const {
  return impl_->draining.load();
}

HttpServer::Counters HttpServer::counters() const {
  Counters c;
  {
    std::lock_guard lock(impl_->stream_mutex);
    c.streams_open = static_cast<long long>(impl_->stream_enders.size());
  }
  c.streams_dropped = impl_->streams_dropped.load();
  c.connections_open = impl_->connections.load();
  c.connections_refused = impl_->connections_refused.load();
  c.connections_evicted = impl_->connections_evicted.load();
  c.queued = impl_->queued.load();
  c.rejected = impl_->rejected.load();
  std::lock_guard lock(impl_->queue_mutex);
  c.dequeued = impl_->dequeued;
  c.queue_seconds = impl_->queue_seconds;
  c.queue_seconds_max = impl_->queue_seconds_max;
  return c;
}

}  // namespace asr::server
