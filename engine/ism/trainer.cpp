#include "engine/ism/trainer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "engine/common/check.hpp"
#include "engine/ism/tracks.hpp"
#include "engine/scene/object_type.hpp"

namespace asr::ism {

namespace {

using geometry::Pose;

struct PairRating {
  bool admissible = false;
  double confidence = 0.0;
  double avg_dist = 0.0;
};

// The direction-relation heuristic for the ordered pair (A, B) (§2.4).
PairRating rate_pair(const Track& a, const Track& b, std::size_t L, const TrainerParameters& p) {
  PairRating out;
  std::vector<std::size_t> common;
  for (std::size_t t = 0; t < L; ++t) {
    if (a.poses[t] && b.poses[t]) common.push_back(t);
  }
  if (common.empty() ||
      static_cast<double>(common.size()) < p.together_ratio * static_cast<double>(L)) {
    return out;
  }
  const double max_dev = geometry::deg_to_rad(p.max_angle_deviation_deg);
  double dist = 0.0;
  int breaks = 0;
  Eigen::Vector3d ref_dir;
  Eigen::Quaterniond ref_rot;
  // The relative orientation of b in a's frame changed by more than the deviation.
  auto turned = [&](const Eigen::Quaterniond& rel) {
    if (!p.orientation_breaks) return false;
    if (b.invariant)
      return geometry::angle_between(rel * scene::kSymmetryAxis, ref_rot * scene::kSymmetryAxis) >
             max_dev;
    return geometry::angular_distance(rel, ref_rot) > max_dev;
  };
  for (std::size_t i = 0; i < common.size(); ++i) {
    const Pose& pa = *a.poses[common[i]];
    const Pose& pb = *b.poses[common[i]];
    dist += (pb.position - pa.position).norm();
    const Eigen::Vector3d u = pa.orientation.conjugate() * (pb.position - pa.position);
    const Eigen::Quaterniond rel = pa.orientation.conjugate() * pb.orientation;
    if (i == 0) {
      ref_dir = u;
      ref_rot = rel;
    } else if (geometry::angle_between(u, ref_dir) > max_dev || turned(rel)) {
      ++breaks;
      ref_dir = u;
      ref_rot = rel;
    }
  }
  const double n = static_cast<double>(common.size());
  out.avg_dist = dist / n;
  out.admissible = static_cast<double>(breaks) < p.static_break_ratio * n;
  out.confidence = 1.0 - static_cast<double>(breaks) / n;
  return out;
}

}  // namespace

void TrainerParameters::validate() const {
  ASR_REQUIRE(
      std::isfinite(static_break_ratio) && static_break_ratio >= 0.0 && static_break_ratio <= 1.0,
      "/static_break_ratio", "must be in [0, 1]");
  ASR_REQUIRE(std::isfinite(together_ratio) && together_ratio >= 0.0 && together_ratio <= 1.0,
              "/together_ratio", "must be in [0, 1]");
  ASR_REQUIRE(std::isfinite(max_angle_deviation_deg) && max_angle_deviation_deg > 0.0 &&
                  max_angle_deviation_deg <= 180.0,
              "/max_angle_deviation_deg", "must be in (0, 180]");
  ASR_REQUIRE(std::isfinite(cluster_confidence_min) && cluster_confidence_min >= 0.0 &&
                  cluster_confidence_min <= 1.0,
              "/cluster_confidence_min", "must be in [0, 1]");
  ASR_REQUIRE(skips >= 0 && skips <= 100000, "/skips", "must be in 0…100000");
  ASR_REQUIRE(std::isfinite(stable_orientation_deg) && stable_orientation_deg >= 0.0 &&
                  stable_orientation_deg <= 180.0,
              "/stable_orientation_deg", "must be in [0, 180]");
  ASR_REQUIRE(std::is_sorted(rotation_invariant_types.begin(), rotation_invariant_types.end()),
              "/rotation_invariant_types", "must be sorted");
}

IsmTree learn_tree(const scene::Demonstration& demo, const TrainerParameters& params,
                   std::vector<TrackReport>* report) {
  params.validate();
  scene::validate_category_name(demo.category, "/category");
  std::vector<Track> tracks = build_tracks(demo, params.skips);
  if (tracks.empty())
    throw Conflict("scene category '" + demo.category +
                   "' has no demonstrated objects to learn from");
  analyse_tracks(tracks, params, report);
  const std::size_t L = tracks.front().poses.size();
  std::vector<int> snapshot_index(L);
  for (std::size_t i = 0; i < L; ++i)
    snapshot_index[i] = static_cast<int>(i * (static_cast<std::size_t>(params.skips) + 1));

  IsmTree tree;
  tree.root = demo.category;
  int k = 0;
  while (params.use_clustering && tracks.size() > 2) {
    // partner(A) for every A, then the best proposed pair.
    int best_a = -1, best_b = -1;
    PairRating best;
    for (std::size_t a = 0; a < tracks.size(); ++a) {
      stop_if_requested(params.stop);
      int partner = -1;
      PairRating pr;
      for (std::size_t b = 0; b < tracks.size(); ++b) {
        if (a == b) continue;
        const PairRating r = rate_pair(tracks[a], tracks[b], L, params);
        if (!r.admissible) continue;
        if (partner < 0 || r.avg_dist < pr.avg_dist) {
          partner = static_cast<int>(b);
          pr = r;
        }
      }
      if (partner < 0) continue;
      if (best_a < 0 || pr.confidence > best.confidence ||
          (pr.confidence == best.confidence && pr.avg_dist < best.avg_dist)) {
        best_a = static_cast<int>(a);
        best_b = partner;
        best = pr;
      }
    }
    if (best_a < 0 || best.confidence <= params.cluster_confidence_min) break;
    const std::string child = demo.category + "_sub" + std::to_string(k++);
    std::vector<Track> pair = {tracks[std::min(best_a, best_b)], tracks[std::max(best_a, best_b)]};
    std::size_t ref = 0;
    Ism m = train_ism(child, pair, snapshot_index, params, &ref);
    Track virt = virtual_track(m, pair[ref]);
    tree.isms.emplace(child, std::move(m));
    tracks.erase(tracks.begin() + std::max(best_a, best_b));
    tracks.erase(tracks.begin() + std::min(best_a, best_b));
    tracks.push_back(std::move(virt));
    std::sort(tracks.begin(), tracks.end(),
              [](const Track& x, const Track& y) { return x.key < y.key; });
  }
  tree.isms.emplace(demo.category,
                    train_ism(demo.category, tracks, snapshot_index, params, nullptr));
  validate_tree(tree);
  return tree;
}

}  // namespace asr::ism
