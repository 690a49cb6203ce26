#pragma once
// A streamed HTTP response read as it arrives (server-sent events): connect, send one GET, then
// read the chunked body piece by piece with deadlines; or stop reading at all (a slow client).
#include <string>
#include <utility>
#include <vector>

namespace asr::test {

class StreamClient {
 public:
  // `receive_buffer` > 0 caps the socket's receive buffer (set before connecting).
  StreamClient(unsigned short port, const std::string& target,
               const std::vector<std::pair<std::string, std::string>>& headers = {},
               int receive_buffer = 0);
  ~StreamClient();
  StreamClient(const StreamClient&) = delete;
  StreamClient& operator=(const StreamClient&) = delete;

  // Reads until the decoded body holds `needle` (true), or the server closed / the deadline
  // passed (false).
  bool wait_for(const std::string& needle, int timeout_ms);
  // Reads until the server closes the connection (true) or the deadline passes (false).
  bool wait_closed(int timeout_ms);

  int status() const { return status_; }
  const std::string& head() const { return head_; }  // status line and headers
  const std::string& body() const { return body_; }  // dechunked
  bool closed() const { return closed_; }
  bool complete() const { return complete_; }  // the terminal chunk arrived

 private:
  bool read_some(int timeout_ms);  // false: closed or nothing before the deadline
  void decode();

  int fd_ = -1;
  std::string raw_, head_, body_;
  int status_ = 0;
  bool closed_ = false, complete_ = false;
};

// The events of a text/event-stream body: (id, event kind, data), in order; comments skipped.
struct SseEvent {
  int id = 0;
  std::string event, data;
};
std::vector<SseEvent> parse_sse(const std::string& body);

}  // namespace asr::test
