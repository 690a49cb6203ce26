#pragma once
// JSON ⇄ ISM learning and recognition types.
#include "engine/ism/recognizer.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/nbv/planner.hpp"
#include "engine/prediction/scene_sampler.hpp"
#include "engine/topology/combinatorial_trainer.hpp"
#include "server/http/json_io.hpp"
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
// The trainers of POST …/model: the heuristic (synchronous) or the relation-topology optimiser
// (a job).
enum class Trainer { Heuristic, Combinatorial };
inline constexpr EnumNames<Trainer, 2> kTrainerNames{
    {{{Trainer::Heuristic, "heuristic"}, {Trainer::Combinatorial, "combinatorial"}}}};
// The body's "trainer" (heuristic when absent); 422 naming /trainer for another name.
Trainer read_trainer(const json& body);
// A job's deadline from the body's deadline_s (default kDefaultLearningDeadlineS).
constexpr double kDefaultLearningDeadlineS = 900.0;
constexpr double kMaxLearningDeadlineS = 86400.0;
double read_learning_deadline(const json& body);
// The optimiser's parameters from a POST …/model body (fields at the top level, each named in
// the 422 of a bad value).
topology::CombinatorialParameters read_combinatorial_parameters(const json& body);
json write_combinatorial_parameters(const topology::CombinatorialParameters& p);
// The optimiser's outcome as a stored model remembers it: cost terms, bounds, relations.
json write_combinatorial_outcome(const topology::CombinatorialResult& r);
// The relations an ISM tree models, as pairs of objects (the viewer's topology graph).
json write_relations(const ism::IsmTree& tree);

// What learning measured per object (the POST …/model answer's "tracks").
json write_track_reports(const std::vector<ism::TrackReport>& report);

json write_model_summary(const std::string& category, const storage::ModelRecord& rec);

inline constexpr EnumNames<ism::Rater, 2> kRaterNames{{{
    {ism::Rater::Simple, "simple"},
    {ism::Rater::Apo, "apo"},
}}};
// Recognition parameters from a request body (fields at the top level).
ism::RecognitionParameters read_recognition_parameters(const json& body);
json write_instance(const ism::SceneInstance& inst);

// A predicted pose as POST /v1/predict answers it, and the same entry read back (the
// predictions of POST /v1/next-best-view, pointer `ptr`). An entry without lines of sight is
// read with none: `orientation` then turns the type's lines into the world.
json write_prediction(const prediction::PosePrediction& p);
struct ReadPrediction {
  nbv::NbvPrediction prediction;
  Eigen::Quaterniond orientation;
  bool has_lines = false;
};
ReadPrediction read_prediction(const json& v, const std::string& ptr);

}  // namespace asr::server
