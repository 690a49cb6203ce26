#include "server/event_stream.hpp"

#include <algorithm>

namespace asr::server {

namespace {
constexpr int kEventsPerPiece = 100;  // a piece the connection writes at once
}

std::string sse_event(const storage::SessionEventRow& event) {
  return "id: " + std::to_string(event.id) + "\nevent: " + event.kind +
         "\ndata: " + write_session_event_text(event) + "\n\n";
}

SessionEventStream::SessionEventStream(SessionManager& manager,
                                       std::shared_ptr<LiveSession> session, int after, int limit,
                                       std::atomic<int>& open)
    : manager_(manager),
      session_(std::move(session)),
      after_(after),
      left_(limit > 0 ? limit : -1),
      open_(open) {
  open_.fetch_add(1);
}

SessionEventStream::~SessionEventStream() {
  manager_.unwatch(*session_, this);
  open_.fetch_sub(1);
}

std::optional<ResponseStream::Piece> SessionEventStream::next(std::function<void()> wake) {
  // Watch before reading: news persisted in between still wakes the stream.
  manager_.watch(*session_, this, std::move(wake));
  const int want = left_ < 0 ? kEventsPerPiece : std::min(left_, kEventsPerPiece);
  const auto page = manager_.events(*session_, after_, want);
  Piece piece;
  for (const auto& e : page.events) {
    piece.data += sse_event(e);
    after_ = e.id;
  }
  if (left_ > 0) left_ -= static_cast<int>(page.events.size());
  if (left_ == 0 && !page.finished) {
    manager_.unwatch(*session_, this);
    piece.last = true;
    return piece;
  }
  if (page.finished) {
    manager_.unwatch(*session_, this);
    const json end = {{"finished", true}, {"last_event_id", after_}};
    piece.data += "event: end\ndata: " + end.dump() + "\n\n";
    piece.last = true;
  }
  if (piece.data.empty()) return std::nullopt;
  return piece;
}

void SessionEventStream::closed() {
  manager_.unwatch(*session_, this);
}

}  // namespace asr::server
