// Dispatch of an import file by its kind (name and first bytes).
#include <cmath>
#include <filesystem>

#include "engine/common/error.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/text_numbers.hpp"
#include "storage/import/xml_reader.hpp"

namespace asr::storage {

namespace fs = std::filesystem;

void ImportReport::add(const ImportReport& o) {
  if (kind.empty())
    kind = o.kind;
  else if (kind != o.kind)
    kind = "mixed";
  categories.insert(categories.end(), o.categories.begin(), o.categories.end());
  object_types.insert(object_types.end(), o.object_types.begin(), o.object_types.end());
  environments.insert(environments.end(), o.environments.begin(), o.environments.end());
  skipped.insert(skipped.end(), o.skipped.begin(), o.skipped.end());
  snapshots += o.snapshots;
  observations += o.observations;
  isms += o.isms;
  votes += o.votes;
}

Eigen::Vector3d parse_offset(std::string_view text, const std::string& name) {
  std::vector<double> v;
  try {
    v = parse_numbers(text, ",", name);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(name, e.what());
  }
  if (v.size() != 3) throw InvalidArgument(name, name + " must be three numbers x,y,z (metres)");
  for (double x : v) {
    if (std::abs(x) > 1000.0) throw InvalidArgument(name, name + " must lie within ±1000 m");
  }
  return {v[0], v[1], v[2]};
}

std::string detect_import_kind(const std::string& file_name, std::string_view head) {
  static constexpr std::string_view kSqliteMagic("SQLite format 3\0", 16);
  if (head.substr(0, 16) == kSqliteMagic) return "asr_ros_database";
  if (file_name.ends_with(".nv.txt")) return "lines_of_sight";
  if (file_name.ends_with(".yaml") || file_name.ends_with(".yml")) return "ros_map";
  const auto first = head.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos && head[first] == '<') {
    // World files give their objects an id or angles; bounding-box files only a type.
    const bool world = head.find("angles=") != std::string_view::npos ||
                       head.find(" id=") != std::string_view::npos;
    if (head.find("<Objects") != std::string_view::npos) return world ? "world" : "bounding_boxes";
    return "";
  }
  if (file_name.ends_with(".sqlite") || file_name.ends_with(".db") ||
      file_name.ends_with(".sqlite3")) {
    return "asr_ros_database";  // will fail as corrupt with a clear message
  }
  return "";
}

ImportReport import_path(Connection& target, const std::string& path,
                         const ImportOptions& options) {
  if (fs::is_directory(path)) return import_objects_folder(target, path);
  const std::string name = fs::path(path).filename().string();
  std::string stem = name;
  for (const char* ext : {".xml", ".yaml", ".yml"}) {
    if (stem.ends_with(ext)) stem = stem.substr(0, stem.size() - std::string(ext).size());
  }
  const std::string environment = options.environment.empty() ? stem : options.environment;
  const std::string kind = detect_import_kind(name, read_head(path, 4096));
  if (kind == "asr_ros_database") return import_asr_ros_database(target, path, options);
  if (kind == "world")
    return import_world_xml(target, read_file(path, 64u << 20), environment, options.offset);
  if (kind == "bounding_boxes")
    return import_bounding_boxes_xml(target, read_file(path, 64u << 20));
  if (kind == "ros_map") return import_ros_map(target, path, environment, options.offset);
  if (kind == "lines_of_sight") {
    // `<Type>.nv.txt`, or `normals.nv.txt` inside the type's folder.
    std::string type = name.substr(0, name.size() - std::string(".nv.txt").size());
    if (type == "normals") type = fs::path(path).parent_path().filename().string();
    const bool invariant = fs::exists(fs::path(path).parent_path() / "rotation_invariant.ri.txt");
    return import_lines_of_sight(target, type, read_file(path, 1 << 20), invariant);
  }
  throw InvalidArgument("/",
                        "'" + path +
                            "': unknown import format (expected an asr-ros SQLite "
                            "database, a world or bounding-box XML, a .nv.txt or a map .yaml)");
}

}  // namespace asr::storage
