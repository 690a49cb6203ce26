#pragma once
// RFC 9457 problem details: the one place where errors become HTTP statuses.
#include <exception>
#include <string>

#include "server/http/http_server.hpp"

namespace asr::server {

// An error raised by the HTTP layer itself (malformed JSON, wrong media type, ...).
class HttpError : public std::exception {
 public:
  HttpError(int status, std::string detail, std::string pointer = "")
      : status_(status), detail_(std::move(detail)), pointer_(std::move(pointer)) {}
  int status() const { return status_; }
  const std::string& detail() const { return detail_; }
  const std::string& pointer() const { return pointer_; }
  const char* what() const noexcept override { return detail_.c_str(); }

 private:
  int status_;
  std::string detail_;
  std::string pointer_;
};

// A problem+json response. `pointer` (a JSON pointer into the request body, or a parameter
// name) is included when non-empty.
HttpResponse problem(int status, const std::string& detail, const std::string& pointer = "",
                     const std::string& instance = "");

// Maps the current exception (asr::Error family, HttpError, anything else) to a problem.
// Call only inside a catch block.
HttpResponse problem_from_current_exception(const std::string& instance);

// The answer for a request whose work was stopped (asr::Cancelled): 503 naming the compute
// deadline it exceeded, or saying that the server stops (the client that left reads nothing).
HttpResponse cancelled_problem(const HttpRequest& req);

}  // namespace asr::server
