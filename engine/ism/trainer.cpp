#include "engine/ism/trainer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "engine/common/check.hpp"
#include "engine/ism/orientation_stability.hpp"
#include "engine/ism/vote_math.hpp"
#include "engine/scene/object_type.hpp"

namespace asr::ism {

namespace {

using geometry::Pose;

// The L optional poses of one (type, id) across the snapshots (§1.3).
struct Track {
  MemberKey key;
  std::vector<std::optional<Pose>> poses;
  int weight = 1;
  double presence = 0.0;
  double movement = 0.0;
  double spread = 0.0;     // orientation spread against the others (rad)
  bool invariant = false;  // rotation-invariant type
};

void finish_track(Track& t, double weight_sum, int present) {
  const std::size_t L = t.poses.size();
  t.presence = L ? static_cast<double>(present) / static_cast<double>(L) : 0.0;
  t.weight = std::max(1, present ? static_cast<int>(std::lround(weight_sum / present)) : 1);
  t.movement = 0.0;
  const Pose* prev = nullptr;
  for (const auto& p : t.poses) {
    if (!p) continue;
    if (prev) t.movement += (p->position - prev->position).norm();
    prev = &*p;
  }
}

std::vector<Track> build_tracks(const scene::Demonstration& demo, int skips) {
  std::vector<std::size_t> used;
  for (std::size_t t = 0; t < demo.snapshots.size(); t += static_cast<std::size_t>(skips) + 1)
    used.push_back(t);
  std::map<MemberKey, Track> by_key;
  std::map<MemberKey, std::pair<double, int>> weights;
  for (std::size_t i = 0; i < used.size(); ++i) {
    for (const auto& o : demo.snapshots[used[i]]) {
      const MemberKey key{o.type, o.instance_id};
      auto& tr = by_key[key];
      if (tr.poses.empty()) {
        tr.key = key;
        tr.poses.resize(used.size());
      }
      tr.poses[i] = o.pose;
      weights[key].first += o.weight;
      ++weights[key].second;
    }
  }
  std::vector<Track> out;
  for (auto& [key, tr] : by_key) {
    finish_track(tr, weights[key].first, weights[key].second);
    out.push_back(std::move(tr));
  }
  return out;  // ordered by (type, id)
}

// Measures every track's orientation stability against the others and, if asked, maps flipped
// orientations back onto the majority first. Fills Track::spread and the report.
void analyse_tracks(std::vector<Track>& tracks, const TrainerParameters& p,
                    std::vector<TrackReport>* report) {
  std::vector<OrientationTrack> in;
  for (auto& tr : tracks) {
    tr.invariant = std::binary_search(p.rotation_invariant_types.begin(),
                                      p.rotation_invariant_types.end(), tr.key.type);
    in.push_back({tr.poses, tr.invariant});
  }
  const auto stability = analyse_orientations(in);
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    // The spread as detected: a detector that flips keeps flipping at run time, so an unfolded
    // track stays a poor reference.
    tracks[i].spread = stability[i].spread_rad;
    int unfolded = 0;
    if (p.unfold_flips) {
      for (std::size_t t : stability[i].flipped_snapshots) {
        auto& pose = *tracks[i].poses[t];
        pose.orientation = (pose.orientation * stability[i].unflip).normalized();
        ++unfolded;
      }
    }
    if (report) {
      report->push_back({tracks[i].key, geometry::rad_to_deg(stability[i].spread_rad),
                         static_cast<int>(stability[i].flipped_snapshots.size()), unfolded,
                         tracks[i].invariant});
    }
  }
}

// The original rule (§2.1): highest presence, then smallest movement, then track order, among
// the tracks `allowed` marks.
std::size_t original_choice(const std::vector<Track>& tracks, const std::vector<char>& allowed) {
  std::size_t best = tracks.size();
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    if (!allowed[i]) continue;
    if (best == tracks.size()) {
      best = i;
      continue;
    }
    const auto& a = tracks[i];
    const auto& b = tracks[best];
    if (a.presence > b.presence || (a.presence == b.presence && a.movement < b.movement)) best = i;
  }
  return best;
}

// Reference choice among `tracks` (in track order): §2.1, or ours (ReferenceRule).
std::size_t choose_reference(const std::vector<Track>& tracks, const TrainerParameters& p) {
  if (!p.reference_type.empty()) {
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      if (tracks[i].key.type == p.reference_type) return i;
    }
  }
  const std::size_t n = tracks.size();
  std::vector<char> allowed(n, 1);
  if (p.reference_rule == ReferenceRule::StableOrientation) {
    const double stable = geometry::deg_to_rad(p.stable_orientation_deg);
    for (std::size_t i = 0; i < n; ++i)
      allowed[i] = !tracks[i].invariant && tracks[i].spread <= stable;
    if (std::find(allowed.begin(), allowed.end(), 1) == allowed.end()) {
      // Nothing stable: the least spread track that is not rotation-invariant, else any.
      std::size_t least = n;
      for (std::size_t i = 0; i < n; ++i) {
        if (!tracks[i].invariant && (least == n || tracks[i].spread < tracks[least].spread))
          least = i;
      }
      std::fill(allowed.begin(), allowed.end(), least == n ? 1 : 0);
      if (least != n) allowed[least] = 1;
    }
  }
  return original_choice(tracks, allowed);
}

// The vote of `member` for `reference`; a rotation-invariant member's predicted orientation is
// canonical: its symmetry axis kept, its twist the reference's (the shortest arc from the
// reference's axis to the member's, applied to the reference).
Vote vote_of(const Track& member, const Pose& member_pose, const Pose& reference, int index) {
  Vote v = make_vote(member_pose, reference, index);
  if (member.invariant && v.radius > 0.0) {
    const Eigen::Vector3d axis = member_pose.orientation * scene::kSymmetryAxis;
    const Eigen::Quaterniond canonical =
        geometry::shortest_arc(reference.orientation * scene::kSymmetryAxis, axis) *
        reference.orientation;
    v.r2o_rot = (reference.orientation.conjugate() * canonical).normalized();
  }
  return v;
}

// Trains one ISM over `tracks` and returns it with the reference track's index.
Ism train_ism(const std::string& name, const std::vector<Track>& tracks,
              const std::vector<int>& snapshot_index, const TrainerParameters& params,
              std::size_t* reference_out) {
  const std::size_t r = choose_reference(tracks, params);
  const Track& ref = tracks[r];
  Ism m;
  m.name = name;
  m.reference = ref.key;
  int e = 0;
  for (const auto& tr : tracks) {
    auto& votes = m.votes[tr.key];
    for (std::size_t t = 0; t < tr.poses.size(); ++t) {
      // Decision (§2.1): a snapshot lacking the reference contributes no votes.
      if (!tr.poses[t] || !ref.poses[t]) continue;
      votes.push_back(vote_of(tr, *tr.poses[t], *ref.poses[t], snapshot_index[t]));
    }
    if (votes.empty()) {
      m.votes.erase(tr.key);
    } else {
      e += tr.weight;  // E = Σ member weights (§2.3)
    }
  }
  m.expected_max_weight = std::max(1, e);
  if (reference_out) *reference_out = r;
  return m;
}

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
    Track virt;
    virt.key = MemberKey{child, ""};
    virt.poses = pair[ref].poses;
    virt.weight = m.expected_max_weight;
    virt.spread = pair[ref].spread;  // the child stands where its reference stands
    int present = 0;
    for (const auto& p : virt.poses) present += p ? 1 : 0;
    finish_track(virt, static_cast<double>(virt.weight) * present, present);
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
