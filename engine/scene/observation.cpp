#include "engine/scene/observation.hpp"

#include <cmath>
#include <set>
#include <utility>

#include "engine/common/check.hpp"

namespace asr::scene {

namespace {
bool has_control_char(const std::string& s) {
  for (unsigned char c : s) {
    if (c < 0x20 || c == 0x7f) return true;
  }
  return false;
}
}  // namespace

void validate_identifier(const std::string& name, const std::string& pointer) {
  ASR_REQUIRE(!name.empty(), pointer, "must not be empty");
  ASR_REQUIRE(name.size() <= 200, pointer, "must be at most 200 characters");
  ASR_REQUIRE(name.find_first_of("/\\%") == std::string::npos, pointer,
              "must not contain '/', '\\' or '%'");
  ASR_REQUIRE(!has_control_char(name), pointer, "must not contain control characters");
  ASR_REQUIRE(name != "." && name != "..", pointer, "must not be '.' or '..'");
  ASR_REQUIRE(name.front() != ' ' && name.back() != ' ', pointer,
              "must not begin or end with a space");
}

void validate_category_name(const std::string& name, const std::string& pointer) {
  validate_identifier(name, pointer);
  ASR_REQUIRE(name.find(kSubIsmMarker) == std::string::npos, pointer,
              "must not contain '_sub' (reserved for sub-ISM names)");
}

void validate_observation(const ObjectObservation& o, const std::string& base_pointer) {
  validate_identifier(o.type, base_pointer + "/type");
  ASR_REQUIRE(o.type.find(kSubIsmMarker) == std::string::npos, base_pointer + "/type",
              "object types must not contain '_sub' (reserved for sub-ISM names)");
  ASR_REQUIRE(o.instance_id.size() <= 200, base_pointer + "/id", "must be at most 200 characters");
  ASR_REQUIRE(!has_control_char(o.instance_id), base_pointer + "/id",
              "must not contain control characters");
  ASR_REQUIRE(std::isfinite(o.weight) && o.weight > 0.0, base_pointer + "/weight",
              "must be a finite number > 0");
  ASR_REQUIRE(std::isfinite(o.confidence) && o.confidence >= 0.0 && o.confidence <= 1.0,
              base_pointer + "/confidence", "must be in [0, 1]");
  ASR_REQUIRE(o.pose.position.allFinite(), base_pointer + "/pose/position", "must be finite");
}

void validate_snapshot(const Snapshot& s, const std::string& base_pointer) {
  std::set<std::pair<std::string, std::string>> seen;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::string p = base_pointer + "/" + std::to_string(i);
    validate_observation(s[i], p);
    ASR_REQUIRE(seen.emplace(s[i].type, s[i].instance_id).second, p,
                "duplicate object (type '" + s[i].type + "', id '" + s[i].instance_id +
                    "') in one snapshot");
  }
}

}  // namespace asr::scene
