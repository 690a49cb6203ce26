#include "engine/prediction/scene_sampler.hpp"

#include <algorithm>
#include <cmath>

#include "engine/common/check.hpp"

namespace asr::prediction {

void PredictionParameters::validate() const {
  ASR_REQUIRE(sample_size >= 1 && sample_size <= kMaxSampleSize, "/sample_size",
              "must be in 1…" + std::to_string(kMaxSampleSize));
  ASR_REQUIRE(std::isfinite(factor) && factor > 0.0 && factor <= 1000.0, "/factor",
              "must be in (0, 1000]");
  ASR_REQUIRE(predictions_per_object >= 0 && predictions_per_object <= kMaxPredictionsPerObject,
              "/predictions_per_object",
              "must be in 0…" + std::to_string(kMaxPredictionsPerObject));
  ASR_REQUIRE(static_cast<long long>(sample_size) * std::max(1, predictions_per_object) <=
                  kMaxPredictionDraws,
              "/sample_size",
              "sample_size × predictions_per_object must be at most " +
                  std::to_string(kMaxPredictionDraws));
}

SampleOutcome sample_instances(const std::vector<BufferedInstance>& buffer, int sample_size,
                               bool equal_per_category, Rng& rng) {
  SampleOutcome out;
  if (buffer.empty()) return out;
  // Preselection: the m best per category, m = the smallest count over the categories.
  std::map<std::string, std::vector<std::size_t>> by_category;
  for (std::size_t i = 0; i < buffer.size(); ++i) by_category[buffer[i].category].push_back(i);
  std::size_t m = buffer.size();
  for (const auto& [cat, v] : by_category) m = std::min(m, v.size());
  for (auto& [cat, v] : by_category) {
    std::sort(v.begin(), v.end(), [&](std::size_t a, std::size_t b) {
      if (buffer[a].confidence != buffer[b].confidence)
        return buffer[a].confidence > buffer[b].confidence;
      return buffer[a].id < buffer[b].id;
    });
    const std::size_t keep = equal_per_category ? m : v.size();
    out.preselected.insert(out.preselected.end(), v.begin(), v.begin() + static_cast<long>(keep));
  }
  // Importance resampling with replacement: P(i) = c_i / Σc via a cumulative table.
  std::vector<double> cumulative;
  double sum = 0.0;
  for (std::size_t i : out.preselected) {
    sum += std::max(0.0, buffer[i].confidence);
    cumulative.push_back(sum);
  }
  for (int d = 0; d < sample_size; ++d) {
    std::size_t pick;
    if (sum > 0.0) {
      const double u = rng.uniform_real() * sum;
      pick = static_cast<std::size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), u) -
                                      cumulative.begin());
      pick = std::min(pick, cumulative.size() - 1);
    } else {
      pick = static_cast<std::size_t>(rng.uniform_index(out.preselected.size()));
    }
    out.draws.push_back(out.preselected[pick]);
  }
  return out;
}

PredictionRound predict_round(
    const std::vector<BufferedInstance>& buffer, const std::map<std::string, CategoryModel>& models,
    const std::map<std::string, std::vector<Eigen::Vector3d>>& lines_by_type,
    const PredictionParameters& params) {
  params.validate();
  PredictionRound round;
  std::vector<BufferedInstance> candidates;
  std::vector<std::size_t> candidate_index;
  for (std::size_t i = 0; i < buffer.size(); ++i) {
    if (buffer[i].missing.empty() || !models.count(buffer[i].category)) continue;
    candidates.push_back(buffer[i]);
    candidate_index.push_back(i);
  }
  Rng rng(params.seed);
  const SampleOutcome s =
      sample_instances(candidates, params.sample_size, params.equal_per_category, rng);
  // k_S: draws per category.
  std::map<std::string, int> draws_per_category;
  std::map<std::size_t, int> times;
  for (std::size_t c : s.draws) {
    ++draws_per_category[candidates[c].category];
    ++times[c];
  }
  for (const auto& [c, n] : times) round.drawn.emplace_back(candidate_index[c], n);
  std::vector<char> drawn(buffer.size());
  for (const auto& [i, n] : round.drawn) drawn[i] = 1;
  for (std::size_t i = 0; i < buffer.size(); ++i) {
    if (!drawn[i]) round.remaining.push_back(i);
  }
  // Predictions for every draw, duplicates included, fused in draw order.
  std::vector<geometry::Pose> poses;
  for (std::size_t c : s.draws) {
    const BufferedInstance& inst = candidates[c];
    const CategoryModel& model = models.at(inst.category);
    const int k = draws_per_category[inst.category];
    const int n =
        params.predictions_per_object > 0
            ? params.predictions_per_object
            : static_cast<int>(std::ceil(params.factor * model.demonstration_length / k - 1e-12));
    for (const auto& key : inst.missing) {
      stop_if_requested(params.stop);
      const auto* path = model.predictor->path(key);
      if (!path) continue;
      poses.clear();
      model.predictor->predict(inst.reference, key, n, rng, poses, &round.compositions);
      const auto lit = lines_by_type.find(key.type);
      for (const auto& pose : poses) {
        PosePrediction p;
        p.type = key.type;
        p.instance_id = key.instance_id;
        p.pose = pose;
        p.category = inst.category;
        p.source_instance = inst.id;
        p.path_length = static_cast<int>(path->size());
        if (lit != lines_by_type.end()) {
          for (const auto& l : lit->second)
            p.lines_of_sight.push_back(LineOfSight{(pose.orientation * l).normalized(), true});
        }
        round.predictions.push_back(std::move(p));
      }
    }
  }
  return round;
}

}  // namespace asr::prediction
