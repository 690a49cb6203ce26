// Import of asr-ros object metadata: `.nv.txt` lines of sight and bounding_box_corners.xml.
#include <algorithm>
#include <filesystem>

#include "engine/common/error.hpp"
#include "engine/scene/object_type.hpp"
#include "engine/scene/observation.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/text_numbers.hpp"
#include "storage/import/xml_reader.hpp"
#include "storage/object_type_store.hpp"

namespace asr::storage {

namespace fs = std::filesystem;

std::vector<Eigen::Vector3d> parse_lines_of_sight(std::string_view text) {
  std::vector<Eigen::Vector3d> lines;
  std::size_t start = 0;
  int index = 0;
  while (start <= text.size()) {
    auto end = text.find(';', start);
    if (end == std::string_view::npos) end = text.size();
    const auto part = text.substr(start, end - start);
    const auto nums = parse_numbers(part, ",", "line of sight " + std::to_string(index));
    if (!nums.empty()) {
      if (nums.size() != 3) {
        throw InvalidArgument("/", "line of sight " + std::to_string(index) + " has " +
                                       std::to_string(nums.size()) + " numbers, expected 3");
      }
      Eigen::Vector3d v(nums[0], nums[1], nums[2]);
      if (v.norm() < 1e-9) {
        throw InvalidArgument("/", "line of sight " + std::to_string(index) + " is a zero vector");
      }
      lines.push_back(v.normalized());
      ++index;
    }
    start = end + 1;
  }
  if (lines.empty()) throw InvalidArgument("/", "no lines of sight in the file");
  return lines;
}

ImportReport import_lines_of_sight(Connection& target, const std::string& type,
                                   std::string_view text, bool rotation_invariant) {
  scene::validate_identifier(type, "/type");
  const auto lines = parse_lines_of_sight(text);
  Transaction tx(target);
  upsert_lines_of_sight(target, type, lines, rotation_invariant);
  tx.commit();
  ImportReport r;
  r.kind = "lines_of_sight";
  r.object_types.push_back(type);
  return r;
}

namespace {

// Group folders in the order recognizers.xml lists them (objectDbRootFolder .../<group>/).
std::vector<std::string> recognizer_group_order(const fs::path& folder) {
  std::vector<std::string> order;
  const fs::path file = folder / "recognizers.xml";
  if (!fs::exists(file)) return order;
  try {
    const auto root = xml::parse(read_file(file.string(), 1 << 20));
    for (const auto& db : root.children) {
      for (const auto& f : db.children) {
        if (f.name != "objectDbRootFolder") continue;
        std::string p = f.text;
        while (!p.empty() &&
               (p.back() == '/' || std::isspace(static_cast<unsigned char>(p.back()))))
          p.pop_back();
        order.push_back(p.substr(p.find_last_of('/') + 1));
      }
    }
  } catch (const InvalidArgument&) {
    order.clear();  // an unreadable recognizers.xml only loses the preference order
  }
  return order;
}

}  // namespace

ImportReport import_objects_folder(Connection& target, const std::string& folder) {
  if (!fs::is_directory(folder)) throw InvalidArgument("/", "'" + folder + "' is not a folder");
  // A type may sit in several groups (e.g. textured_objects/Smacks and descriptor_objects/Smacks):
  // the group listed first in recognizers.xml wins, then the first group by name.
  const auto group_order = recognizer_group_order(folder);
  auto group_rank = [&](const fs::path& dir) {
    const std::string group = fs::relative(dir, folder).begin()->string();
    const auto it = std::find(group_order.begin(), group_order.end(), group);
    return it == group_order.end() ? group_order.size()
                                   : static_cast<std::size_t>(it - group_order.begin());
  };
  std::map<std::string, fs::path> chosen;  // type -> chosen .nv.txt file
  std::map<std::string, std::size_t> chosen_rank;
  std::map<std::string, bool> invariant;
  std::vector<fs::path> dirs;
  for (const auto& e : fs::recursive_directory_iterator(folder)) {
    if (e.is_directory()) dirs.push_back(e.path());
  }
  std::sort(dirs.begin(), dirs.end());
  for (const auto& dir : dirs) {
    std::vector<fs::path> nv;
    for (const auto& f : fs::directory_iterator(dir)) {
      const std::string n = f.path().filename().string();
      if (f.is_regular_file() && n.size() > 7 && n.ends_with(".nv.txt")) nv.push_back(f.path());
    }
    if (nv.empty()) continue;
    std::sort(nv.begin(), nv.end());
    const std::string type = dir.filename().string();
    fs::path pick = nv.front();
    for (const auto& p : nv) {
      if (p.filename() == "normals.nv.txt") pick = p;
    }
    for (const auto& p : nv) {
      if (p.filename() == type + ".nv.txt") pick = p;
    }
    const std::size_t rank = group_rank(dir);
    if (chosen.count(type) && chosen_rank[type] <= rank) continue;
    chosen[type] = pick;
    chosen_rank[type] = rank;
    invariant[type] = fs::exists(dir / "rotation_invariant.ri.txt");
  }
  ImportReport r;
  r.kind = "lines_of_sight";
  Transaction tx(target);
  for (const auto& [type, path] : chosen) {
    scene::validate_identifier(type, "/type");
    if (type.find(scene::kSubIsmMarker) != std::string::npos) continue;
    std::vector<Eigen::Vector3d> lines;
    const std::string text = read_file(path.string(), 1 << 20);
    // An empty file gives no lines: the type keeps (or gets) the default lines of sight, as
    // the original did for types without a normals file.
    if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
      r.skipped.push_back(type);
      continue;
    }
    try {
      lines = parse_lines_of_sight(text);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("/", path.string() + ": " + e.what());
    }
    upsert_lines_of_sight(target, type, lines, invariant[type]);
    r.object_types.push_back(type);
  }
  tx.commit();
  return r;
}

ImportReport import_bounding_boxes_xml(Connection& target, std::string_view text) {
  const auto root = xml::parse(text);
  if (root.name != "Objects") throw InvalidArgument("/", "root element must be <Objects>");
  std::vector<std::pair<std::string, std::array<Eigen::Vector3d, 8>>> boxes;
  for (std::size_t i = 0; i < root.children.size(); ++i) {
    const auto& e = root.children[i];
    const std::string where = "Object " + std::to_string(i);
    if (e.name != "Object") throw InvalidArgument("/", where + ": expected <Object>");
    const auto* type = e.attribute("type");
    if (!type) throw InvalidArgument("/", where + ": missing attribute 'type'");
    scene::validate_identifier(*type, "/type");
    const auto nums = parse_numbers(e.text, ",", where + " (" + *type + ")");
    if (nums.size() != 24) {
      throw InvalidArgument(
          "/", where + " (" + *type + "): expected 24 numbers, got " + std::to_string(nums.size()));
    }
    std::array<Eigen::Vector3d, 8> c;
    for (int k = 0; k < 8; ++k)
      c[k] = Eigen::Vector3d(nums[3 * k], nums[3 * k + 1], nums[3 * k + 2]);
    boxes.emplace_back(*type, c);
  }
  ImportReport r;
  r.kind = "bounding_boxes";
  Transaction tx(target);
  for (const auto& [type, c] : boxes) {
    upsert_bounding_box(target, type, c);
    r.object_types.push_back(type);
  }
  tx.commit();
  return r;
}

}  // namespace asr::storage
