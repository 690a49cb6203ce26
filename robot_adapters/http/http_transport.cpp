#include "robot_adapters/http/http_transport.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <optional>

#include "engine/common/error.hpp"

namespace asr::robot_adapters {

namespace beast = boost::beast;
namespace http = beast::http;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

HttpUrl HttpUrl::parse(const std::string& url) {
  const std::string scheme = "http://";
  if (url.rfind(scheme, 0) != 0)
    throw InvalidArgument("url", "must start with http:// (got '" + url + "')");
  const std::string rest = url.substr(scheme.size());
  const auto slash = rest.find('/');
  const std::string authority = rest.substr(0, slash);
  HttpUrl u;
  u.base = slash == std::string::npos ? "" : rest.substr(slash);
  while (!u.base.empty() && u.base.back() == '/') u.base.pop_back();
  const auto colon = authority.rfind(':');
  u.host = authority.substr(0, colon);
  u.port = colon == std::string::npos ? "80" : authority.substr(colon + 1);
  if (u.host.empty()) throw InvalidArgument("url", "has no host");
  if (u.port.empty() || u.port.find_first_not_of("0123456789") != std::string::npos ||
      u.port.size() > 5)
    throw InvalidArgument("url", "has an invalid port '" + u.port + "'");
  return u;
}

namespace {

// Runs the exchange as a chain of asynchronous operations on a private io_context so that one
// deadline (tcp_stream::expires_after) covers connecting, writing and reading.
class Exchange {
 public:
  Exchange(const HttpUrl& url, const HttpExchange& call, std::chrono::milliseconds timeout)
      : url_(url), stream_(ioc_), timeout_(timeout) {
    request_.method(call.method == "POST" ? http::verb::post : http::verb::get);
    request_.target(url.base + call.target);
    request_.version(11);
    request_.set(http::field::host, url.host + ":" + url.port);
    request_.set(http::field::user_agent, "asr-server");
    request_.set(http::field::accept, "application/json, application/problem+json");
    for (const auto& [k, v] : call.headers) request_.set(k, v);
    if (!call.body.empty()) {
      request_.set(http::field::content_type, "application/json");
      request_.body() = call.body;
    }
    request_.prepare_payload();
    parser_.body_limit(16 * 1024 * 1024);
  }

  HttpAnswer run() {
    tcp::resolver resolver(ioc_);
    beast::error_code ec;
    const auto endpoints = resolver.resolve(url_.host, url_.port, ec);
    if (ec) throw TransportError("cannot resolve " + url_.host + ": " + ec.message());
    stream_.expires_after(timeout_);
    stream_.async_connect(endpoints, [this](beast::error_code e, const tcp::endpoint&) {
      if (e) return fail("cannot connect", e);
      http::async_write(stream_, request_, [this](beast::error_code e2, std::size_t) {
        if (e2) return fail("cannot send", e2);
        http::async_read(stream_, buffer_, parser_, [this](beast::error_code e3, std::size_t) {
          if (e3) return fail("no answer", e3);
          done_ = true;
        });
      });
    });
    ioc_.run();
    if (!done_) throw TransportError(error_);
    const auto& res = parser_.get();
    HttpAnswer a;
    a.status = static_cast<int>(res.result_int());
    a.content_type = std::string(res[http::field::content_type]);
    a.location = std::string(res[http::field::location]);
    a.body = res.body();
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    return a;
  }

 private:
  void fail(const char* what, beast::error_code e) {
    error_ = std::string(what) + " (" + url_.host + ":" + url_.port + "): " +
             (e == beast::error::timeout
                  ? std::string("timed out after ") + std::to_string(timeout_.count()) + " ms"
                  : e.message());
  }

  const HttpUrl& url_;
  asio::io_context ioc_;
  beast::tcp_stream stream_;
  std::chrono::milliseconds timeout_;
  http::request<http::string_body> request_;
  beast::flat_buffer buffer_;
  http::response_parser<http::string_body> parser_;
  bool done_ = false;
  std::string error_;
};

}  // namespace

HttpAnswer http_exchange(const HttpUrl& url, const HttpExchange& call,
                         std::chrono::milliseconds timeout) {
  Exchange e(url, call, timeout);
  return e.run();
}

}  // namespace asr::robot_adapters
