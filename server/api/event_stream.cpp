#include "server/api/event_stream.hpp"

#include <algorithm>

namespace asr::server {

namespace {
constexpr int kEventsPerPiece = 25;  // a piece the connection writes at once
// A piece stops growing past this many bytes (each open stream holds at most one piece).
constexpr std::size_t kPieceBytes = 32u << 10;
}  // namespace

std::string sse_event(const storage::SessionEventRow& event) {
  return "id: " + std::to_string(event.id) + "\nevent: " + event.kind +
         "\ndata: " + write_session_event_text(event) + "\n\n";
}

SessionEventStream::SessionEventStream(SessionManager& manager, std::string session_id, int after,
                                       int limit, std::atomic<int>& open)
    : manager_(manager),
      id_(std::move(session_id)),
      after_(after),
      left_(limit > 0 ? limit : -1),
      open_(open) {
  open_.fetch_add(1);
}

SessionEventStream::~SessionEventStream() {
  manager_.unwatch(id_, this);
  open_.fetch_sub(1);
}

std::optional<ResponseStream::Piece> SessionEventStream::next(std::function<void()> wake) {
  // Watch before reading: news persisted in between still wakes the stream.
  manager_.watch(id_, this, std::move(wake));
  const int want = left_ < 0 ? kEventsPerPiece : std::min(left_, kEventsPerPiece);
  const auto page = manager_.stream_events(id_, after_, want);
  Piece piece;
  std::size_t sent = 0;
  for (const auto& [id, text] : page.events) {
    if (piece.data.size() >= kPieceBytes) break;  // the rest comes with the next piece
    piece.data += *text;
    after_ = id;
    ++sent;
  }
  const bool finished = page.finished && sent == page.events.size();
  if (left_ > 0) left_ -= static_cast<int>(sent);
  if (left_ == 0 && !finished) {
    manager_.unwatch(id_, this);
    piece.last = true;
    return piece;
  }
  if (finished) {
    manager_.unwatch(id_, this);
    const json end = {{"finished", true}, {"last_event_id", after_}};
    piece.data += "event: end\ndata: " + end.dump() + "\n\n";
    piece.last = true;
  }
  if (piece.data.empty()) return std::nullopt;
  return piece;
}

void SessionEventStream::closed() {
  manager_.unwatch(id_, this);
}

}  // namespace asr::server
