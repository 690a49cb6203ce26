#include "server/recognizer_cache.hpp"

#include "storage/model_store.hpp"
#include "storage/scene_store.hpp"

namespace asr::server {

std::shared_ptr<const ism::Recognizer> RecognizerCache::get(storage::Connection& c,
                                                            const std::string& category) {
  storage::require_category(c, category);
  const auto version = storage::model_version(c, category);
  if (!version) return nullptr;
  {
    std::lock_guard lock(mutex_);
    auto it = entries_.find(category);
    if (it != entries_.end() && it->second.version == *version) return it->second.recognizer;
  }
  auto record = storage::load_model(c, category);
  if (!record) return nullptr;
  // Models imported from asr-ros are evaluated as the original library does (docs/ALGORITHMS.md).
  const auto compat =
      record->source == "imported" ? ism::Compatibility::AsrRos : ism::Compatibility::Spec;
  auto rec = std::make_shared<const ism::Recognizer>(std::move(record->tree), compat);
  std::lock_guard lock(mutex_);
  entries_[category] = Entry{*version, rec};
  return rec;
}

}  // namespace asr::server
