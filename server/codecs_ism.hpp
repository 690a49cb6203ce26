#pragma once
// JSON ⇄ ISM learning and recognition types.
#include "engine/ism/recognizer.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/prediction/scene_sampler.hpp"
#include "server/json_io.hpp"
#include "storage/model_store.hpp"

namespace asr::server {

// The sizes that drive the cost of a request (the spec's maxItems/maximum are these).
constexpr std::size_t kMaxRecognitionObjects = 1000;
// Instances one recognition answer holds at most (each is ~1.5 KB of JSON): a request whose
// answer would hold more is refused, naming max_results_per_category.
constexpr std::size_t kMaxAnswerInstances = 5000;
using prediction::kMaxPredictionDraws;  // the engine's caps, one for every route
using prediction::kMaxPredictionsPerObject;
using prediction::kMaxSampleSize;
constexpr std::size_t kMaxCategoriesPerRequest = 1000;

ism::TrainerParameters read_trainer_parameters(const json& body);
json write_trainer_parameters(const ism::TrainerParameters& p);
// What learning measured per object (the POST …/model answer's "tracks").
json write_track_reports(const std::vector<ism::TrackReport>& report);

json write_model_summary(const std::string& category, const storage::ModelRecord& rec);

// Recognition parameters from a request body (fields at the top level).
ism::RecognitionParameters read_recognition_parameters(const json& body);
json write_instance(const ism::SceneInstance& inst);

}  // namespace asr::server
