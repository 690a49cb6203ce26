#pragma once
// Object type metadata in SQLite. Functions run inside the caller's transaction.
#include <optional>
#include <string>
#include <vector>

#include "engine/scene/object_type.hpp"
#include "storage/connection.hpp"

namespace asr::storage {

// Inserts or replaces the whole record. Returns true if the type was new.
bool put_object_type(Connection& c, const scene::ObjectTypeInfo& info);
std::optional<scene::ObjectTypeInfo> get_object_type(Connection& c, const std::string& type);
std::vector<scene::ObjectTypeInfo> list_object_types(Connection& c);
bool delete_object_type(Connection& c, const std::string& type);
// The names of the rotation-invariant types, sorted (what the trainer and the recognizer take).
std::vector<std::string> rotation_invariant_types(Connection& c);

// Importer helpers: set one field, creating the type with defaults if it is new.
// Return true if the type was new.
bool upsert_lines_of_sight(Connection& c, const std::string& type,
                           const std::vector<Eigen::Vector3d>& lines, bool rotation_invariant);
bool upsert_bounding_box(Connection& c, const std::string& type,
                         const std::array<Eigen::Vector3d, 8>& corners);

}  // namespace asr::storage
