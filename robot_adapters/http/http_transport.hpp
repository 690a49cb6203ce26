#pragma once
// One HTTP/1.1 exchange with a robot-side bridge over plain TCP (Boost.Beast), with a deadline
// for the whole exchange. A connection per call: robot calls are seconds apart.
#include <chrono>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace asr::robot_adapters {

struct HttpExchange {
  std::string method;  // "GET", "POST"
  std::string target;  // path and query, appended to the base path of the URL
  std::string body;    // JSON when not empty
  std::vector<std::pair<std::string, std::string>> headers;
};

struct HttpAnswer {
  int status = 0;
  std::string content_type;
  std::string location;
  std::string body;
};

// No answer: the connection failed, broke or the deadline passed.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "http://host:port/base" split into its parts; throws InvalidArgument("url", …).
struct HttpUrl {
  std::string host;
  std::string port;
  std::string base;  // "" or "/base" without a trailing slash
  static HttpUrl parse(const std::string& url);
};

HttpAnswer http_exchange(const HttpUrl& url, const HttpExchange& call,
                         std::chrono::milliseconds timeout);

}  // namespace asr::robot_adapters
