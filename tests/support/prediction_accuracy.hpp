#pragma once
// Leave-one-out accuracy of object pose prediction, for bench_prediction_accuracy and the unit
// tests: learn a tree without one snapshot, then drop each object of that snapshot in turn,
// recognize the rest and predict the dropped object back from the best instance.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "engine/common/random.hpp"
#include "engine/ism/recognizer.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/prediction/pose_predictor.hpp"

namespace asr::test {

struct DropResult {
  ism::MemberKey key;
  std::vector<double> errors_m;     // predicted vs true position, one per prediction
  bool has_stable_partner = false;  // some other object's offset varies < 2 cm over the demo
};

// Whether `key` has a partner whose offset to it (world frame) varies by less than `tol_m` (RMS
// deviation from the mean over the snapshots holding both).
inline bool has_stable_partner(const scene::Demonstration& demo, const ism::MemberKey& key,
                               double tol_m = 0.02) {
  std::map<ism::MemberKey, std::vector<Eigen::Vector3d>> offsets;
  for (const auto& snap : demo.snapshots) {
    const scene::ObjectObservation* self = nullptr;
    for (const auto& o : snap) {
      if (o.type == key.type && o.instance_id == key.instance_id) self = &o;
    }
    if (!self) continue;
    for (const auto& o : snap) {
      if (&o != self)
        offsets[{o.type, o.instance_id}].push_back(o.pose.position - self->pose.position);
    }
  }
  for (const auto& [partner, d] : offsets) {
    if (d.size() < 2) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& v : d) mean += v;
    mean /= static_cast<double>(d.size());
    double sq = 0.0;
    for (const auto& v : d) sq += (v - mean).squaredNorm();
    if (std::sqrt(sq / static_cast<double>(d.size())) < tol_m) return true;
  }
  return false;
}

// Learns without snapshot `t`, then predicts each object of snapshot t `n` times from the best
// instance recognized on the others (no prediction if nothing is recognized).
inline std::vector<DropResult> leave_one_out(const scene::Demonstration& demo, std::size_t t,
                                             const ism::TrainerParameters& trainer,
                                             const ism::RecognitionParameters& recognition, int n,
                                             std::uint64_t seed) {
  scene::Demonstration train = demo;
  train.snapshots.erase(train.snapshots.begin() + static_cast<long>(t));
  const ism::Recognizer recognizer(ism::learn_tree(train, trainer));
  const prediction::PosePredictor predictor(recognizer.tree());
  std::vector<DropResult> out;
  const auto& snapshot = demo.snapshots[t];
  for (std::size_t d = 0; d < snapshot.size(); ++d) {
    const auto& dropped = snapshot[d];
    DropResult r;
    r.key = {dropped.type, dropped.instance_id};
    r.has_stable_partner = has_stable_partner(demo, r.key);
    scene::Snapshot rest = snapshot;
    rest.erase(rest.begin() + static_cast<long>(d));
    if (!rest.empty() && predictor.path(r.key)) {
      const auto instances = recognizer.recognize(rest, recognition);
      if (!instances.empty()) {
        Rng rng(seed + 7919 * d);
        std::vector<geometry::Pose> poses;
        predictor.predict(instances.front().reference_pose, r.key, n, rng, poses);
        for (const auto& p : poses)
          r.errors_m.push_back((p.position - dropped.pose.position).norm());
      }
    }
    out.push_back(std::move(r));
  }
  return out;
}

inline Eigen::Quaterniond small_turn(std::mt19937_64& rng, double sigma_rad) {
  std::normal_distribution<double> n(0.0, sigma_rad);
  return Eigen::Quaterniond(Eigen::AngleAxisd(n(rng), Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(n(rng), Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(n(rng), Eigen::Vector3d::UnitX()));
}

// A breakfast-like setting of four static objects (3 mm, 0.3° noise). The Jar is always present
// and the others miss one snapshot each, so the original rule makes the Jar the reference; its
// detected orientation flips by 180° about `flip_axis` (Jar frame) in `flip_rate` of the
// snapshots.
inline scene::Demonstration flipping_jar(double flip_rate, const Eigen::Vector3d& flip_axis, int L,
                                         std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.003);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  struct Obj {
    const char* type;
    Eigen::Vector3d p;
    Eigen::Quaterniond q;
  };
  const std::vector<Obj> objs = {
      {"Jar",
       {0.0, 0.0, 0.8},
       Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()))},
      {"Plate", {0.35, 0.05, 0.75}, Eigen::Quaterniond::Identity()},
      {"Cup",
       {0.3, 0.25, 0.78},
       Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ()))},
      {"Box",
       {-0.2, 0.3, 0.85},
       Eigen::Quaterniond(Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitX()))},
  };
  scene::Demonstration demo;
  demo.category = "breakfast";
  for (int t = 0; t < L; ++t) {
    scene::Snapshot s;
    for (std::size_t i = 0; i < objs.size(); ++i) {
      if (i > 0 && t == static_cast<int>(i) * 7) continue;  // each other object misses once
      Eigen::Quaterniond q = objs[i].q * small_turn(rng, geometry::deg_to_rad(0.3));
      if (i == 0 && u(rng) < flip_rate)
        q = q * Eigen::Quaterniond(Eigen::AngleAxisd(geometry::kPi, flip_axis));
      const Eigen::Vector3d p = objs[i].p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      s.push_back({objs[i].type, "", geometry::Pose(p, q), 1.0, 1.0});
    }
    demo.snapshots.push_back(std::move(s));
  }
  return demo;
}

inline double fraction_within(const std::vector<double>& errors, double tol_m) {
  if (errors.empty()) return 0.0;
  return static_cast<double>(std::count_if(errors.begin(), errors.end(),
                                           [tol_m](double e) { return e <= tol_m; })) /
         static_cast<double>(errors.size());
}

inline double median_of(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace asr::test
