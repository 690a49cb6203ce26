#pragma once
// How the simulated MILD errs (docs/ALGORITHMS.md "Simulated sensing"): a detector with noise,
// misses that grow towards the edge of the view, invalid poses, false positives and per-type
// ranges, and a base and PTU that end near, not at, their goal. Every draw comes from the
// simulator's seeded generators: the same seed, the same errors.
#include <map>
#include <optional>
#include <string>

#include "engine/common/enum_names.hpp"

namespace asr::robot_adapters {

struct DetectorModel {
  double position_noise_m = 0.0;       // σ per axis of a detection's position
  double orientation_noise_rad = 0.0;  // σ of each of three small rotations about x, y, z
  // A detection whose pose is wrong: a random orientation and a position up to 0.2 m off.
  double invalid_pose_probability = 0.0;
  double miss_probability = 0.0;  // anywhere in the view
  // Added towards the edge of what the camera sees well: p = miss + edge_miss · (1 − u_d·u_n),
  // u_d by the depth's distance from the middle of the frustum, u_n by the angle between the
  // view and the object's best line of sight (the shapes of the planner's utility, seed §4.6).
  double edge_miss_probability = 0.0;
  // Per detection request: the probability of one detection of a searched type (an id the
  // world holds for it) at a random place in the view.
  double false_positive_rate = 0.0;
  // Per type: objects farther from the camera are not detected (types absent: the far plane).
  std::map<std::string, double> range_m;
  // Every detection is an object where it stands (misses aside): nothing to confirm.
  bool exact() const {
    return position_noise_m == 0 && orientation_noise_rad == 0 && invalid_pose_probability == 0 &&
           false_positive_rate == 0;
  }
};

enum class DetectorPreset {
  Perfect,   // every visible object exactly where it is, nothing else
  Original,  // asr-ros's fake recognizer: σ 5 mm, σ 0.02 rad per axis, 1 % invalid poses
};
inline constexpr EnumNames<DetectorPreset, 2> kDetectorPresetNames{{{
    {DetectorPreset::Perfect, "perfect"},
    {DetectorPreset::Original, "original"},
}}};
DetectorModel detector_preset(DetectorPreset preset);
// What a session's simulated robot detects with when its request names no preset (chosen by
// bench_session_matrix, docs/PERFORMANCE.md).
inline constexpr DetectorPreset kDefaultDetectorPreset = DetectorPreset::Original;

struct MotionModel {
  double base_position_noise_m = 0.0;       // σ per axis of where the base stops
  double base_orientation_noise_rad = 0.0;  // σ of its heading
  double ptu_noise_rad = 0.0;               // σ of pan and tilt
};

// Settings as a session or sim-robot gives them: a preset, then fields that override it. The
// checks name the field (InvalidArgument with the pointer below `ptr`).
void validate(const DetectorModel& d, const std::string& ptr);
void validate(const MotionModel& m, const std::string& ptr);

}  // namespace asr::robot_adapters
