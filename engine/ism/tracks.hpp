#pragma once
// The tracks of a demonstration (ALGORITHMS.md §1.3, §2.1–2.3) and the training of one ISM over
// some of them: shared by the trainers (the agglomerative heuristic and the relation-topology
// optimisation).
#include <optional>
#include <string>
#include <vector>

#include "engine/geometry/pose.hpp"
#include "engine/ism/ism_model.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/scene/observation.hpp"

namespace asr::ism {

// The L optional poses of one (type, id) across the snapshots (§1.3).
struct Track {
  MemberKey key;
  std::vector<std::optional<geometry::Pose>> poses;
  int weight = 1;
  double presence = 0.0;
  double movement = 0.0;
  double spread = 0.0;     // orientation spread against the others (rad)
  bool invariant = false;  // rotation-invariant type
};

// Weight, presence and movement of a track from its poses (`weight_sum` over `present` poses).
void finish_track(Track& t, double weight_sum, int present);
// The tracks of every (skips+1)-th snapshot, ordered by (type, id).
std::vector<Track> build_tracks(const scene::Demonstration& demo, int skips);
// Measures every track's orientation stability against the others and, if asked, maps flipped
// orientations back onto the majority first. Fills Track::spread and the report.
void analyse_tracks(std::vector<Track>& tracks, const TrainerParameters& p,
                    std::vector<TrackReport>* report);
// Reference choice among `tracks` (in track order): §2.1, or ours (ReferenceRule).
std::size_t choose_reference(const std::vector<Track>& tracks, const TrainerParameters& p);
// One ISM over `tracks` with tracks[reference] as its reference: one vote per member and
// snapshot where both are present (§2.2), E = Σ member weights (§2.3).
Ism train_ism_with_reference(const std::string& name, const std::vector<Track>& tracks,
                             std::size_t reference, const std::vector<int>& snapshot_index);
// The same with the reference chosen by choose_reference; returns its index in *reference_out.
Ism train_ism(const std::string& name, const std::vector<Track>& tracks,
              const std::vector<int>& snapshot_index, const TrainerParameters& params,
              std::size_t* reference_out);
// The stand-in of a child ISM among its parent's tracks: the child's name, id "", the poses
// of its reference track, weight E(child).
Track virtual_track(const Ism& child, const Track& child_reference);

}  // namespace asr::ism
