#pragma once
// Observations, snapshots and demonstrations (ALGORITHMS.md §1.1–1.2).
#include <string>
#include <vector>

#include "engine/geometry/pose.hpp"

namespace asr::scene {

// One detected (or demonstrated) object in the world frame.
struct ObjectObservation {
  std::string type;         // non-empty, never contains "_sub"
  std::string instance_id;  // "" = unknown: matches every id of the type
  geometry::Pose pose;      // world frame
  double confidence = 1.0;  // detector confidence in [0, 1], informational
  double weight = 1.0;      // unit in which ISM scores count, > 0
};

// The observations recorded at one moment; at most one per (type, instance_id).
using Snapshot = std::vector<ObjectObservation>;

struct Demonstration {
  std::string category;
  std::vector<Snapshot> snapshots;  // ordered, t = 0 … L−1
};

// The substring reserved for ISM names (§1.5).
inline constexpr const char* kSubIsmMarker = "_sub";

// Throws InvalidArgument (pointer relative to `base_pointer`) for an empty type, a type
// containing "_sub", an id with control characters, a weight ≤ 0 or non-finite, a
// confidence outside [0, 1].
void validate_observation(const ObjectObservation& o, const std::string& base_pointer);

// Validates each observation and rejects a duplicate (type, instance_id) within one snapshot.
void validate_snapshot(const Snapshot& s, const std::string& base_pointer);

// Category names: non-empty, at most 200 characters, no "_sub", no '/' or control characters.
void validate_category_name(const std::string& name, const std::string& pointer);

// Object type names and other identifiers: non-empty, ≤ 200 chars, no '/', '\', '%' or control
// chars, not '.' or '..', no leading or trailing space (they are path segments of the API).
void validate_identifier(const std::string& name, const std::string& pointer);

}  // namespace asr::scene
