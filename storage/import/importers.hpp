#pragma once
// Importers of the asr-ros formats (ALGORITHMS.md §1.6, §11.3; asr-ros object metadata; ROS
// map_server maps). Each import runs in ONE transaction on the target connection: all of it
// or nothing.
//
// Re-import policy:
//  - asr-ros databases: a category that already exists is skipped and reported in `skipped`
//    (nothing of it is touched) unless `replace` is set, which deletes and re-creates it
//    (with its demonstrations and model).
//  - object metadata sets the field it carries (lines of sight or bounding box) on the type,
//    creating it with defaults: importing the same file again changes nothing.
//  - world files set the object placements and maps set the occupancy grid of an
//    environment, creating it if needed and keeping its other parts: idempotent as well.
#include <cstddef>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "engine/scene/environment.hpp"
#include "storage/connection.hpp"

namespace asr::storage {

struct ImportReport {
  std::string kind;  // asr_ros_database | world | bounding_boxes | lines_of_sight | ros_map
  std::vector<std::string> categories;    // categories created (or replaced)
  std::vector<std::string> object_types;  // types created or updated
  std::vector<std::string> environments;  // environments created or updated
  // Categories already present (not replaced); for an objects/ folder, the types whose
  // lines-of-sight file is empty (they keep the default lines).
  std::vector<std::string> skipped;
  int snapshots = 0;
  int observations = 0;
  int isms = 0;
  int votes = 0;

  void add(const ImportReport& other);
};

// The most scene categories one asr-ros database may bring (the bundled recordings hold ≤ 10).
constexpr std::size_t kMaxCategoriesPerImport = 1000;

struct ImportOptions {
  bool replace = false;  // asr-ros databases: replace existing categories
  // Requested when the import must stop (its deadline, the client leaving, shutdown): the
  // importer throws asr::Cancelled and its transaction stores nothing.
  std::stop_token stop;
  // Environment name for world files and maps; empty = derived from the file name.
  std::string environment;
  // Added to every recorded and placed position (metres): moves a recording and its world from
  // the frame they were recorded in (e.g. the camera's) into the robot's map frame. Model votes
  // are relative poses and stay as they are; a map's origin moves by (x, y).
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

// "x,y,z" in metres, each within ±1000 (the text form of ImportOptions::offset on the command
// line and in the HTTP query). Throws InvalidArgument(name, ...) otherwise.
Eigen::Vector3d parse_offset(std::string_view text, const std::string& name);

// The kind of an import file, from its name and first bytes; "" if unknown.
std::string detect_import_kind(const std::string& file_name, std::string_view head);

// asr-ros ISM database (current or legacy schema) at `source_path`, opened read-only.
ImportReport import_asr_ros_database(Connection& target, const std::string& source_path,
                                     const ImportOptions& options);

// World XML (<Objects><Object type id mesh angles>…</Object></Objects>).
std::vector<scene::ObjectPlacement> parse_world_xml(std::string_view text);
ImportReport import_world_xml(Connection& target, std::string_view text,
                              const std::string& environment,
                              const Eigen::Vector3d& offset = Eigen::Vector3d::Zero());

// bounding_box_corners.xml (<Objects><Object type="T">24 numbers</Object>…</Objects>).
ImportReport import_bounding_boxes_xml(Connection& target, std::string_view text);

// `.nv.txt` lines of sight ("x,y,z;x,y,z;…").
std::vector<Eigen::Vector3d> parse_lines_of_sight(std::string_view text);
ImportReport import_lines_of_sight(Connection& target, const std::string& type,
                                   std::string_view text, bool rotation_invariant);
// A whole asr-ros objects/ folder: every folder holding a `.nv.txt` is a type (the folder
// name); `<Type>.nv.txt` is preferred, then `normals.nv.txt`, then the first by name.
ImportReport import_objects_folder(Connection& target, const std::string& folder);

// ROS map_server map (.yaml + the image it names, PGM P5/P2).
scene::OccupancyGrid load_ros_map(const std::string& yaml_path);
ImportReport import_ros_map(Connection& target, const std::string& yaml_path,
                            const std::string& environment,
                            const Eigen::Vector3d& offset = Eigen::Vector3d::Zero());

// Imports one file or folder by its detected kind (used by `asr-server import`).
ImportReport import_path(Connection& target, const std::string& path, const ImportOptions& options);

}  // namespace asr::storage
