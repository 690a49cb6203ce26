#include "engine/ism/tracks.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "engine/ism/orientation_stability.hpp"
#include "engine/ism/vote_math.hpp"
#include "engine/scene/object_type.hpp"

namespace asr::ism {

using geometry::Pose;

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

namespace {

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

}  // namespace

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

namespace {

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

}  // namespace

Ism train_ism_with_reference(const std::string& name, const std::vector<Track>& tracks,
                             std::size_t r, const std::vector<int>& snapshot_index) {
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
  return m;
}

Ism train_ism(const std::string& name, const std::vector<Track>& tracks,
              const std::vector<int>& snapshot_index, const TrainerParameters& params,
              std::size_t* reference_out) {
  const std::size_t r = choose_reference(tracks, params);
  if (reference_out) *reference_out = r;
  return train_ism_with_reference(name, tracks, r, snapshot_index);
}

Track virtual_track(const Ism& child, const Track& child_reference) {
  Track virt;
  virt.key = MemberKey{child.name, ""};
  virt.poses = child_reference.poses;
  virt.weight = child.expected_max_weight;
  virt.spread = child_reference.spread;  // the child stands where its reference stands
  int present = 0;
  for (const auto& p : virt.poses) present += p ? 1 : 0;
  finish_track(virt, static_cast<double>(virt.weight) * present, present);
  return virt;
}

}  // namespace asr::ism
