#pragma once
// A session's events as server-sent events over one held-open response: what is stored after
// Last-Event-ID first, then each event as the session persists it, then an `end` event when the
// session will add no more. No thread waits for news: the session wakes the stream.
#include <atomic>
#include <memory>
#include <string>

#include "server/api/session_codec.hpp"
#include "server/http/http_server.hpp"
#include "server/service/session_manager.hpp"

namespace asr::server {

class SessionEventStream : public ResponseStream {
 public:
  // `open` counts the streams alive (for the metrics and the stream limit). `limit` > 0 ends the
  // response after that many events (without `end`: the client reconnects for more).
  SessionEventStream(SessionManager& manager, std::string session_id, int after, int limit,
                     std::atomic<int>& open);
  ~SessionEventStream() override;
  SessionEventStream(const SessionEventStream&) = delete;
  SessionEventStream& operator=(const SessionEventStream&) = delete;

  std::optional<Piece> next(std::function<void()> wake) override;
  void closed() override;

 private:
  SessionManager& manager_;
  std::string id_;
  int after_;
  int left_;  // events until the response ends; < 0 = no limit
  std::atomic<int>& open_;
};

// One event in the text/event-stream format (id, event kind, the event as JSON data).
std::string sse_event(const storage::SessionEventRow& event);

}  // namespace asr::server
