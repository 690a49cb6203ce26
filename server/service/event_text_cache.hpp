#pragma once
// The text form of stored session events (the API's text/event-stream pieces, made by the
// `Format` it is given), shared by every stream of a session: written once per event, not once
// per stream and event, and kept for the sessions streamed most recently up to a byte budget
// (the least recently used leave first).
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "storage/session_store.hpp"

namespace asr::server {

class EventTextCache {
 public:
  using Text = std::shared_ptr<const std::string>;
  using Format = std::function<std::string(const storage::SessionEventRow&)>;
  EventTextCache(std::size_t budget_bytes, Format format)
      : budget_(budget_bytes), format_(std::move(format)) {}

  struct Hit {
    std::vector<std::pair<int, Text>> events;  // ascending ids after `after`, contiguous
    bool through_last = false;  // they reach the last event the session has persisted
  };
  // The events of session `id` after `after`, at most `limit`, as far as the cache holds them.
  Hit find(const std::string& id, int after, int limit);
  // Caches rows (ascending ids); `last` is the id of the session's last persisted event when
  // the caller knows it (-1: unknown). Returns their texts. `only_if_streamed`: nothing is
  // cached for a session no stream has asked for.
  std::vector<std::pair<int, Text>> add(const std::string& id,
                                        const std::vector<storage::SessionEventRow>& rows, int last,
                                        bool only_if_streamed = false);
  void forget(const std::string& id);
  std::size_t bytes() const;

 private:
  struct Entry {
    std::map<int, Text> texts;
    int last = -1;
    std::size_t bytes = 0;
    std::uint64_t used = 0;
  };
  void evict_for(const std::string& keep);

  std::size_t budget_;
  Format format_;
  mutable std::mutex mutex_;
  std::map<std::string, Entry> entries_;
  std::size_t bytes_ = 0;
  std::uint64_t clock_ = 0;
};

}  // namespace asr::server
