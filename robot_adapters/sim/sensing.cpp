#include "robot_adapters/sim/sensing.hpp"

#include <cmath>
#include <sstream>

#include "codec/json_fields.hpp"
#include "engine/common/error.hpp"

namespace asr::robot_adapters {

DetectorModel detector_preset(DetectorPreset preset) {
  DetectorModel d;
  if (preset == DetectorPreset::Original) {
    // asr-ros fake_object_recognition's defaults (docs/ALGORITHMS.md "Simulated sensing").
    d.position_noise_m = 0.005;
    d.orientation_noise_rad = 0.02;
    d.invalid_pose_probability = 0.01;
  }
  return d;
}

namespace {

void check_range(double v, double lo, double hi, const std::string& ptr, const char* unit) {
  if (std::isfinite(v) && v >= lo && v <= hi) return;
  std::ostringstream msg;
  msg << "must be in [" << lo << ", " << hi << "]" << unit;
  throw InvalidArgument(ptr, msg.str());
}

}  // namespace

void validate(const DetectorModel& d, const std::string& ptr) {
  check_range(d.position_noise_m, 0, 0.5, ptr + "/position_noise_m", " m");
  check_range(d.orientation_noise_rad, 0, 1.0, ptr + "/orientation_noise_rad", " rad");
  check_range(d.invalid_pose_probability, 0, 1, ptr + "/invalid_pose_probability", "");
  check_range(d.miss_probability, 0, 1, ptr + "/miss_probability", "");
  check_range(d.edge_miss_probability, 0, 1, ptr + "/edge_miss_probability", "");
  check_range(d.false_positive_rate, 0, 1, ptr + "/false_positive_rate", "");
  for (const auto& [type, r] : d.range_m)
    check_range(r, 0, 100, json_fields::pointer_append(ptr + "/range_m", type), " m");
}

void validate(const MotionModel& m, const std::string& ptr) {
  check_range(m.base_position_noise_m, 0, 1.0, ptr + "/base_position_noise_m", " m");
  check_range(m.base_orientation_noise_rad, 0, 1.0, ptr + "/base_orientation_noise_rad", " rad");
  check_range(m.ptu_noise_rad, 0, 1.0, ptr + "/ptu_noise_rad", " rad");
}

}  // namespace asr::robot_adapters
