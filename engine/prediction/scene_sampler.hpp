#pragma once
// Scene-model sampling and the prediction round (ALGORITHMS.md §4.3–4.5, §5; seed §4.5.2,
// Algorithms 20–21): preselect the m best partial instances per category, draw n_r of them
// with replacement in proportion to their confidence, and predict the missing objects of every
// draw. Instances are identified by value (their id), never by address.
#include <map>
#include <stop_token>
#include <string>
#include <vector>

#include "engine/geometry/pose.hpp"
#include "engine/ism/ism_model.hpp"
#include "engine/prediction/pose_predictor.hpp"

namespace asr::prediction {

struct BufferedInstance {
  std::string id;  // value id (ism::SceneInstance::id)
  std::string category;
  double confidence = 0.0;
  geometry::Pose reference;
  std::vector<ism::MemberKey> missing;
};

// The largest sampling a prediction round does (the cost grows with their product).
constexpr int kMaxSampleSize = 10000;
constexpr int kMaxPredictionsPerObject = 10000;
constexpr long long kMaxPredictionDraws = 1000000;  // sample_size × predictions_per_object

struct PredictionParameters {
  int sample_size = 20;            // n_r
  bool equal_per_category = true;  // preselection of m per category
  double factor = 1.0;             // g in n_P = ⌈g·L_S/k_S⌉
  int predictions_per_object = 0;  // > 0 overrides n_P per draw and missing object
  std::uint64_t seed = 1;
  std::stop_token stop;  // predict_round() throws Cancelled once it is requested

  void validate() const;  // InvalidArgument naming the field
};

struct CategoryModel {
  const PosePredictor* predictor = nullptr;
  int demonstration_length = 1;  // L_S
};

struct LineOfSight {
  Eigen::Vector3d direction;  // world frame, unit
  bool active = true;
};

struct PosePrediction {
  std::string type;
  std::string instance_id;
  geometry::Pose pose;
  std::string category;
  std::string source_instance;  // id of the instance it was predicted from
  int path_length = 0;
  std::vector<LineOfSight> lines_of_sight;
};

struct SampleOutcome {
  std::vector<std::size_t> preselected;  // buffer indices kept by preselection
  std::vector<std::size_t> draws;        // buffer indices in draw order (with repetitions)
};

// Preselection and importance resampling (§5.2) over the buffer (every entry is a candidate).
SampleOutcome sample_instances(const std::vector<BufferedInstance>& buffer, int sample_size,
                               bool equal_per_category, Rng& rng);

struct PredictionRound {
  std::vector<PosePrediction> predictions;
  std::vector<std::pair<std::size_t, int>> drawn;  // distinct buffer indices and their draw counts
  std::vector<std::size_t> remaining;              // buffer indices not drawn
  std::size_t compositions = 0;
};

// One round: sample, then predict every draw's missing objects with fresh draws (§4.3–4.5).
// Instances without missing objects are not candidates. `lines_by_type` holds object-frame
// lines of sight (types without an entry get none).
PredictionRound predict_round(
    const std::vector<BufferedInstance>& buffer, const std::map<std::string, CategoryModel>& models,
    const std::map<std::string, std::vector<Eigen::Vector3d>>& lines_by_type,
    const PredictionParameters& params);

}  // namespace asr::prediction
