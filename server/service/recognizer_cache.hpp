#pragma once
// Compiled models per category (recognizer and pose predictor), reused while the stored model
// is unchanged (keyed by the model's row id, which every save renews). Thread-safe.
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "engine/ism/recognizer.hpp"
#include "engine/prediction/pose_predictor.hpp"
#include "storage/connection.hpp"

namespace asr::server {

struct CompiledModel {
  explicit CompiledModel(ism::Recognizer r, int demonstration_length)
      : recognizer(std::move(r)),
        predictor(recognizer.tree()),
        demonstration_length(demonstration_length) {}
  ism::Recognizer recognizer;
  prediction::PosePredictor predictor;  // refers to recognizer.tree()
  int demonstration_length;             // L_S
};

class RecognizerCache {
 public:
  // The compiled model of the category's current model; nullptr if it has none. Throws
  // NotFound for an unknown category.
  std::shared_ptr<const CompiledModel> get(storage::Connection& c, const std::string& category);

 private:
  struct Entry {
    std::int64_t version;
    std::shared_ptr<const CompiledModel> model;
  };
  std::mutex mutex_;
  std::map<std::string, Entry> entries_;
};

}  // namespace asr::server
