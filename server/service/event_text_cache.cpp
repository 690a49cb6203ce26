#include "server/service/event_text_cache.hpp"

namespace asr::server {

EventTextCache::Hit EventTextCache::find(const std::string& id, int after, int limit) {
  std::lock_guard lock(mutex_);
  Hit hit;
  auto it = entries_.find(id);
  if (it == entries_.end()) return hit;
  Entry& e = it->second;
  e.used = ++clock_;
  int next = after + 1;
  for (auto t = e.texts.find(next);
       t != e.texts.end() && t->first == next && static_cast<int>(hit.events.size()) < limit;
       ++t, ++next)
    hit.events.emplace_back(t->first, t->second);
  hit.through_last = e.last >= 0 && next - 1 >= e.last;
  return hit;
}

std::vector<std::pair<int, EventTextCache::Text>> EventTextCache::add(
    const std::string& id, const std::vector<storage::SessionEventRow>& rows, int last,
    bool only_if_streamed) {
  std::vector<std::pair<int, Text>> out;
  std::lock_guard lock(mutex_);
  auto it = entries_.find(id);
  if (it == entries_.end()) {
    if (only_if_streamed) return out;
    it = entries_.emplace(id, Entry{}).first;
  }
  Entry& e = it->second;
  e.used = ++clock_;
  for (const auto& row : rows) {
    auto [t, added] = e.texts.emplace(row.id, nullptr);
    if (added) {
      t->second = std::make_shared<const std::string>(format_(row));
      e.bytes += t->second->size();
      bytes_ += t->second->size();
    }
    out.emplace_back(row.id, t->second);
  }
  e.last = std::max(e.last, last);
  evict_for(id);
  return out;
}

void EventTextCache::forget(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto it = entries_.find(id);
  if (it == entries_.end()) return;
  bytes_ -= it->second.bytes;
  entries_.erase(it);
}

std::size_t EventTextCache::bytes() const {
  std::lock_guard lock(mutex_);
  return bytes_;
}

void EventTextCache::evict_for(const std::string& keep) {
  while (bytes_ > budget_ && entries_.size() > 1) {
    auto oldest = entries_.end();
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->first != keep && (oldest == entries_.end() || it->second.used < oldest->second.used))
        oldest = it;
    }
    if (oldest == entries_.end()) break;
    bytes_ -= oldest->second.bytes;
    entries_.erase(oldest);
  }
  // One session alone over the budget keeps its latest events (the earliest are read again
  // from the database when a stream asks for them).
  auto it = entries_.find(keep);
  while (bytes_ > budget_ && it != entries_.end() && it->second.texts.size() > 1) {
    auto first = it->second.texts.begin();
    it->second.bytes -= first->second->size();
    bytes_ -= first->second->size();
    it->second.texts.erase(first);
  }
}

}  // namespace asr::server
