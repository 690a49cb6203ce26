#pragma once
// A blocking HTTP/1.1 client for the integration tests (one connection per request), and a
// raw socket exchange for requests no well-behaved client would send.
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace asr::test {

struct HttpResult {
  int status = 0;
  std::string content_type;
  std::string body;
  std::map<std::string, std::string> headers;  // lower-case names
  nlohmann::json json() const { return nlohmann::json::parse(body); }
  std::string header(const std::string& lower) const {
    auto it = headers.find(lower);
    return it == headers.end() ? "" : it->second;
  }
};

HttpResult http_request(unsigned short port, const std::string& method, const std::string& target,
                        const std::string& body = "", const std::string& content_type = "",
                        const std::vector<std::pair<std::string, std::string>>& headers = {});

// A GET that must be answered within `timeout_ms` (connect included): status 0 if it was not
// (refused, reset, or no whole answer in time).
HttpResult http_get_within(unsigned short port, const std::string& target, int timeout_ms);

// Sends `bytes` as they are and returns everything the server sends back until it closes the
// connection (or `timeout_ms` passes).
std::string raw_exchange(unsigned short port, const std::string& bytes, int timeout_ms = 5000);

}  // namespace asr::test
