#include "engine/ism/orientation_stability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/scene/object_type.hpp"

namespace asr::ism {

namespace {

using geometry::kPi;

// The relative orientations of b in a's frame over their common snapshots.
struct Relation {
  std::vector<std::size_t> snapshots;
  std::vector<Eigen::Quaterniond> rotations;
};

Relation relation(const OrientationTrack& a, const OrientationTrack& b) {
  Relation r;
  for (std::size_t t = 0; t < a.poses.size() && t < b.poses.size(); ++t) {
    if (!a.poses[t] || !b.poses[t]) continue;
    r.snapshots.push_back(t);
    r.rotations.push_back(a.poses[t]->orientation.conjugate() * b.poses[t]->orientation);
  }
  return r;
}

// Angle between two relative rotations; for a rotation-invariant partner only its symmetry axis.
double difference(const Eigen::Quaterniond& x, const Eigen::Quaterniond& y, bool axis_only) {
  if (axis_only) return geometry::angle_between(x * scene::kSymmetryAxis, y * scene::kSymmetryAxis);
  return geometry::angular_distance(x, y);
}

// The rotation with the smallest sum of differences to the others (at most 64 candidates, evenly
// spread, so that long demonstrations stay cheap).
std::size_t medoid(const std::vector<Eigen::Quaterniond>& q, bool axis_only) {
  const std::size_t n = q.size();
  const std::size_t stride = std::max<std::size_t>(1, n / 64);
  std::size_t best = 0;
  double best_sum = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; i += stride) {
    double sum = 0.0;
    for (std::size_t j = 0; j < n && sum < best_sum; ++j) sum += difference(q[i], q[j], axis_only);
    if (sum < best_sum) {
      best_sum = sum;
      best = i;
    }
  }
  return best;
}

double percentile90(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(0.9 * v.size())) - 1)];
}

struct PairSpread {
  double spread = std::numeric_limits<double>::infinity();
  std::vector<double> deviations;  // per common snapshot
  Relation rel;
  std::size_t centre = 0;
};

PairSpread pair_spread(const OrientationTrack& a, const OrientationTrack& b) {
  PairSpread p;
  p.rel = relation(a, b);
  if (p.rel.rotations.size() < 2) return p;
  p.centre = medoid(p.rel.rotations, b.rotation_invariant);
  for (const auto& q : p.rel.rotations)
    p.deviations.push_back(difference(q, p.rel.rotations[p.centre], b.rotation_invariant));
  p.spread = percentile90(p.deviations);
  return p;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::infinity();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

std::vector<OrientationStability> analyse_orientations(
    const std::vector<OrientationTrack>& tracks) {
  const std::size_t n = tracks.size();
  std::vector<std::vector<PairSpread>> pairs(n, std::vector<PairSpread>(n));
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = 0; b < n; ++b) {
      if (a != b) pairs[a][b] = pair_spread(tracks[a], tracks[b]);
    }
  }
  std::vector<OrientationStability> out(n);
  for (std::size_t a = 0; a < n; ++a) {
    std::vector<double> spreads;
    for (std::size_t b = 0; b < n; ++b) {
      if (b != a && std::isfinite(pairs[a][b].spread)) spreads.push_back(pairs[a][b].spread);
    }
    out[a].spread_rad = median(spreads);
  }
  if (n < 3) return out;
  for (std::size_t a = 0; a < n; ++a) {
    // The partner that is itself the most stable tells a's flips apart from its own.
    std::size_t partner = n;
    for (std::size_t b = 0; b < n; ++b) {
      if (b == a || tracks[b].rotation_invariant || !std::isfinite(pairs[a][b].spread)) continue;
      if (partner == n || out[b].spread_rad < out[partner].spread_rad) partner = b;
    }
    if (partner == n || tracks[a].rotation_invariant) continue;
    const PairSpread& p = pairs[a][partner];
    std::vector<std::size_t> minority;
    for (std::size_t i = 0; i < p.deviations.size(); ++i) {
      if (p.deviations[i] > kPi / 2) minority.push_back(i);
    }
    // A flip is a second cluster about 180° from the first (at most half of the snapshots).
    if (minority.empty() || 2 * minority.size() > p.deviations.size()) continue;
    std::vector<Eigen::Quaterniond> flipped;
    for (std::size_t i : minority) flipped.push_back(p.rel.rotations[i]);
    const Eigen::Quaterniond minor = flipped[medoid(flipped, false)];
    const Eigen::Quaterniond major = p.rel.rotations[p.centre];
    // r_flipped = F⁻¹ ⊗ r for a flip F of a's detection (q_a' = q_a ⊗ F): unflip = F⁻¹.
    const Eigen::Quaterniond unflip = (minor * major.conjugate()).normalized();
    if (geometry::angular_distance(unflip, Eigen::Quaterniond::Identity()) <
        geometry::deg_to_rad(150))
      continue;
    out[a].unflip = unflip;
    for (std::size_t i : minority) out[a].flipped_snapshots.push_back(p.rel.snapshots[i]);
  }
  return out;
}

}  // namespace asr::ism
