#include "engine/topology/cost.hpp"

#include <algorithm>
#include <cmath>

#include "engine/common/error.hpp"
#include "engine/common/random.hpp"
#include "engine/prediction/pose_predictor.hpp"

namespace asr::topology {

using geometry::Pose;

namespace {

// An object the recognition of a held-out snapshot cannot predict counts as this far off.
constexpr double kUnpredictedM = 1.0;

std::vector<std::size_t> present_in(const ism::Track& t) {
  std::vector<std::size_t> out;
  for (std::size_t s = 0; s < t.poses.size(); ++s) {
    if (t.poses[s]) out.push_back(s);
  }
  return out;
}

scene::ObjectObservation observation(const ism::Track& t, const Pose& pose) {
  scene::ObjectObservation o;
  o.type = t.key.type;
  o.instance_id = t.key.instance_id;
  o.pose = pose;
  o.weight = t.weight;
  return o;
}

// The tracks restricted to some snapshots (in that order).
std::vector<ism::Track> restricted(const std::vector<ism::Track>& tracks,
                                   const std::vector<std::size_t>& snapshots) {
  std::vector<ism::Track> out = tracks;
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    out[i].poses.clear();
    for (std::size_t s : snapshots) out[i].poses.push_back(tracks[i].poses[s]);
  }
  return out;
}

// max(0, (v − lo)/(hi − lo)); 0 when the bounds coincide.
double normalised(double v, double lo, double hi) {
  if (!(hi > lo)) return 0.0;
  return std::max(0.0, (v - lo) / (hi - lo));
}

}  // namespace

std::vector<TestSet> generate_test_sets(const std::vector<ism::Track>& tracks, int count,
                                        std::uint64_t seed) {
  std::vector<TestSet> out;
  if (tracks.empty()) return out;
  Rng rng(seed);
  for (int i = 0; i < count; ++i) {
    const std::size_t a = rng.uniform_index(tracks.size());
    const auto anchor_at = present_in(tracks[a]);
    if (anchor_at.empty()) continue;
    const Pose anchor = *tracks[a].poses[anchor_at[rng.uniform_index(anchor_at.size())]];
    TestSet set;
    for (std::size_t o = 0; o < tracks.size(); ++o) {
      if (o == a) {
        set.objects.push_back(observation(tracks[o], anchor));
        continue;
      }
      std::vector<std::size_t> common;
      for (std::size_t s : anchor_at) {
        if (tracks[o].poses[s]) common.push_back(s);
      }
      if (common.empty()) continue;
      const std::size_t s = common[rng.uniform_index(common.size())];
      const Pose relative = tracks[a].poses[s]->inverse().compose(*tracks[o].poses[s]);
      set.objects.push_back(observation(tracks[o], anchor.compose(relative)));
    }
    out.push_back(std::move(set));
  }
  return out;
}

CostModel::CostModel(std::vector<ism::Track> tracks, std::vector<int> snapshot_index,
                     std::string category, CostParameters params, Executor* executor,
                     std::stop_token stop)
    : tracks_(std::move(tracks)),
      snapshot_index_(std::move(snapshot_index)),
      category_(std::move(category)),
      params_(std::move(params)),
      executor_(executor),
      stop_(std::move(stop)),
      relatable_(relatable_pairs(tracks_)) {
  const int n = objects();
  test_sets_ = generate_test_sets(tracks_, params_.test_sets, params_.seed);
  // The valid test sets are those the fully meshed model accepts.
  if (auto full = tree(Topology::fully_meshed(n))) {
    const ism::Recognizer r(std::move(full->tree));
    for (auto& set : test_sets_) {
      stop_if_requested(stop_);
      const auto found = r.recognize(set.objects, params_.recognition);
      set.valid = !found.empty() && found.front().confidence >= params_.accept;
    }
  }
  // Two folds of the snapshots (even, odd): learn on one, predict the other's objects.
  const std::size_t L = snapshot_index_.size();
  if (params_.gamma > 0.0 && L >= 4) {
    for (std::size_t f = 0; f < 2; ++f) {
      Fold fold;
      std::vector<std::size_t> train, held;
      for (std::size_t s = 0; s < L; ++s) (s % 2 == f ? held : train).push_back(s);
      fold.train = restricted(tracks_, train);
      for (std::size_t s : train) fold.snapshot_index.push_back(snapshot_index_[s]);
      const std::size_t keep = std::min<std::size_t>(
          held.size(), static_cast<std::size_t>(std::max(0, params_.held_out)));
      for (std::size_t k = 0; k < keep; ++k) fold.held_out.push_back(held[k * held.size() / keep]);
      folds_.push_back(std::move(fold));
    }
  }
  // The bounds: the stars and the fully meshed topology.
  std::vector<Topology> extremes;
  for (int c = 0; c < n; ++c) extremes.push_back(Topology::star(n, c));
  extremes.push_back(Topology::fully_meshed(n));
  std::vector<CostTerms> measured(extremes.size());
  Executor& ex = executor_ ? *executor_ : inline_executor();
  ex.run(extremes.size(), [&](std::size_t i) { measured[i] = measure(extremes[i]); });
  full_ = measured.back();
  measured.pop_back();
  stars_ = measured;
  bounds_.fp_min = full_.false_positives;
  bounds_.work_max = 1.05 * full_.work;
  bool first = true;
  for (const auto& s : stars_) {
    if (!std::isfinite(s.work)) continue;
    bounds_.fp_max =
        first ? s.false_positives : std::max<double>(bounds_.fp_max, s.false_positives);
    bounds_.work_min = first ? s.work : std::min(bounds_.work_min, s.work);
    first = false;
  }
  bounds_.prediction_min = full_.prediction_m;
  bounds_.prediction_max = full_.prediction_m;
  for (const auto& s : stars_) {
    if (!std::isfinite(s.prediction_m)) continue;
    bounds_.prediction_min = std::min(bounds_.prediction_min, s.prediction_m);
    bounds_.prediction_max = std::max(bounds_.prediction_max, s.prediction_m);
  }
  combine(full_);
  for (auto& s : stars_) combine(s);
  std::lock_guard lock(memo_mutex_);
  for (std::size_t i = 0; i < extremes.size(); ++i)
    memo_.emplace(extremes[i].key(), i + 1 < extremes.size() ? stars_[i] : full_);
}

std::optional<TopologyTree> CostModel::tree(const Topology& t) const {
  return tree_from_topology(tracks_, snapshot_index_, t, category_, params_.max_levels);
}

std::size_t CostModel::evaluations() const {
  std::lock_guard lock(memo_mutex_);
  return memo_.size();
}

CostTerms CostModel::measure(const Topology& t) const {
  CostTerms terms;
  terms.work = std::numeric_limits<double>::infinity();
  terms.prediction_m = std::numeric_limits<double>::infinity();
  auto built = tree(t);
  if (!built) return terms;
  const ism::Recognizer r(std::move(built->tree));
  double work = 0.0;
  for (const auto& set : test_sets_) {
    stop_if_requested(stop_);
    ism::RecognitionStats stats;
    const auto found = r.recognize(set.objects, params_.recognition, &stats);
    const bool accepted = !found.empty() && found.front().confidence >= params_.accept;
    if (accepted && !set.valid) ++terms.false_positives;
    work += static_cast<double>(stats.votes_cast + stats.support_tests);
  }
  terms.work = test_sets_.empty() ? 0.0 : work / static_cast<double>(test_sets_.size());
  terms.prediction_m = prediction_error(t);
  return terms;
}

// Per fold: learn the topology's tree on the other snapshots, then drop each object of each
// held-out snapshot in turn, recognise the rest and predict it back from the best instance.
double CostModel::prediction_error(const Topology& t) const {
  if (folds_.empty()) return 0.0;
  std::map<std::size_t, std::pair<double, int>> per_object;  // track → (error sum, count)
  for (std::size_t f = 0; f < folds_.size(); ++f) {
    const Fold& fold = folds_[f];
    auto built =
        tree_from_topology(fold.train, fold.snapshot_index, t, category_, params_.max_levels);
    if (!built) return std::numeric_limits<double>::infinity();
    const ism::Recognizer r(std::move(built->tree));
    const prediction::PosePredictor predictor(r.tree());
    for (std::size_t s : fold.held_out) {
      stop_if_requested(stop_);
      for (std::size_t o = 0; o < tracks_.size(); ++o) {
        if (!tracks_[o].poses[s]) continue;
        scene::Snapshot rest;
        for (std::size_t k = 0; k < tracks_.size(); ++k) {
          if (k != o && tracks_[k].poses[s])
            rest.push_back(observation(tracks_[k], *tracks_[k].poses[s]));
        }
        if (rest.empty()) continue;
        double error = kUnpredictedM;
        const auto found = r.recognize(rest, params_.recognition);
        if (!found.empty() && predictor.path(tracks_[o].key)) {
          Rng rng(params_.seed ^ (0x9E3779B97F4A7C15ull * (f * 131071 + s * 8191 + o + 1)));
          std::vector<Pose> poses;
          predictor.predict(found.front().reference_pose, tracks_[o].key,
                            std::max(1, params_.predictions), rng, poses);
          double sum = 0.0;
          for (const auto& p : poses) sum += (p.position - tracks_[o].poses[s]->position).norm();
          error = std::min(kUnpredictedM, sum / static_cast<double>(poses.size()));
        }
        auto& acc = per_object[o];
        acc.first += error;
        acc.second += 1;
      }
    }
  }
  if (per_object.empty()) return 0.0;
  double total = 0.0;
  for (const auto& [o, acc] : per_object) total += acc.first / acc.second;
  return total / static_cast<double>(per_object.size());
}

double CostModel::combine(CostTerms& t) const {
  const auto& b = bounds_;
  const bool beyond = !std::isfinite(t.work) || !std::isfinite(t.prediction_m) ||
                      t.false_positives > b.fp_max || t.work > b.work_max ||
                      (params_.gamma > 0.0 && t.prediction_m > b.prediction_max * (1 + 1e-12));
  t.cost = beyond
               ? std::numeric_limits<double>::infinity()
               : params_.alpha * normalised(t.false_positives, b.fp_min, b.fp_max) +
                     params_.beta * normalised(t.work, b.work_min, b.work_max) +
                     params_.gamma * normalised(t.prediction_m, b.prediction_min, b.prediction_max);
  return t.cost;
}

CostTerms CostModel::evaluate(const Topology& t) {
  return evaluate(std::vector<Topology>{t}).front();
}

std::vector<CostTerms> CostModel::evaluate(const std::vector<Topology>& ts) {
  std::vector<CostTerms> out(ts.size());
  std::vector<std::size_t> todo;
  {
    std::lock_guard lock(memo_mutex_);
    for (std::size_t i = 0; i < ts.size(); ++i) {
      auto it = memo_.find(ts[i].key());
      if (it != memo_.end()) {
        out[i] = it->second;
      } else if (std::none_of(todo.begin(), todo.end(),
                              [&](std::size_t j) { return ts[j] == ts[i]; })) {
        todo.push_back(i);
      }
    }
  }
  std::vector<CostTerms> measured(todo.size());
  Executor& ex = executor_ ? *executor_ : inline_executor();
  ex.run(todo.size(), [&](std::size_t k) { measured[k] = measure(ts[todo[k]]); });
  std::lock_guard lock(memo_mutex_);
  for (std::size_t k = 0; k < todo.size(); ++k) {
    combine(measured[k]);
    memo_.emplace(ts[todo[k]].key(), measured[k]);
  }
  for (std::size_t i = 0; i < ts.size(); ++i) out[i] = memo_.at(ts[i].key());
  return out;
}

}  // namespace asr::topology
