#pragma once
// Compiled recognizers per category, reused while the stored model is unchanged (keyed by
// the model's row id, which every save renews). Thread-safe.
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "engine/ism/recognizer.hpp"
#include "storage/sqlite.hpp"

namespace asr::server {

class RecognizerCache {
 public:
  // The recognizer of the category's current model; nullptr if it has none. Throws NotFound
  // for an unknown category.
  std::shared_ptr<const ism::Recognizer> get(storage::Connection& c, const std::string& category);

 private:
  struct Entry {
    std::int64_t version;
    std::shared_ptr<const ism::Recognizer> recognizer;
  };
  std::mutex mutex_;
  std::map<std::string, Entry> entries_;
};

}  // namespace asr::server
