#include "server/service/recognizer_cache.hpp"

#include <algorithm>

#include "storage/model_store.hpp"
#include "storage/scene_store.hpp"

namespace asr::server {

std::shared_ptr<const CompiledModel> RecognizerCache::get(storage::Connection& c,
                                                          const std::string& category) {
  storage::require_category(c, category);
  const auto version = storage::model_version(c, category);
  if (!version) return nullptr;
  {
    std::lock_guard lock(mutex_);
    auto it = entries_.find(category);
    if (it != entries_.end() && it->second.version == *version) return it->second.model;
  }
  auto record = storage::load_model(c, category);
  if (!record) return nullptr;
  // L_S: the demonstration length; for a model without recordings, the longest vote list.
  int length = storage::get_category(c, category)->snapshots;
  if (length == 0) {
    for (const auto& [name, m] : record->tree.isms) {
      for (const auto& [key, votes] : m.votes)
        length = std::max(length, static_cast<int>(votes.size()));
    }
  }
  // Models imported from asr-ros are evaluated as the original library does (docs/ALGORITHMS.md).
  const auto compat =
      record->source == "imported" ? ism::Compatibility::AsrRos : ism::Compatibility::Spec;
  auto model = std::make_shared<const CompiledModel>(
      ism::Recognizer(std::move(record->tree), compat), std::max(1, length));
  std::lock_guard lock(mutex_);
  entries_[category] = Entry{*version, model};
  return model;
}

}  // namespace asr::server
