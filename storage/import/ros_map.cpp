// Import of ROS map_server maps: a YAML file (read with yaml-cpp) naming a PGM image beside it,
// its resolution, origin, thresholds and mode. Pixels become occupancy values as map_server
// does: with p = (255 − v)/255 (or v/255 when negated), p > occupied_thresh → 100,
// p < free_thresh → 0, else −1 (unknown) in trinary mode (the default), or 1…99 in proportion
// in scale mode; raw mode takes the pixel value (0…100, else −1). Image row 0 is the top of
// the map; grid row 0 is the bottom.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "engine/common/error.hpp"
#include "engine/scene/observation.hpp"
#include "storage/environment_store.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/text_numbers.hpp"

namespace asr::storage {

namespace fs = std::filesystem;

namespace {

struct Pgm {
  int width = 0, height = 0, maxval = 255;
  std::vector<int> pixels;
};

Pgm read_pgm(const std::string& data) {
  std::size_t pos = 0;
  auto token = [&]() {
    for (;;) {
      while (pos < data.size() && std::isspace(static_cast<unsigned char>(data[pos]))) ++pos;
      if (pos < data.size() && data[pos] == '#') {
        while (pos < data.size() && data[pos] != '\n') ++pos;
        continue;
      }
      break;
    }
    const auto b = pos;
    while (pos < data.size() && !std::isspace(static_cast<unsigned char>(data[pos]))) ++pos;
    return data.substr(b, pos - b);
  };
  const std::string magic = token();
  if (magic != "P5" && magic != "P2") throw InvalidArgument("/", "map image is not a PGM (P5/P2)");
  Pgm p;
  try {
    p.width = std::stoi(token());
    p.height = std::stoi(token());
    p.maxval = std::stoi(token());
  } catch (const std::exception&) {
    throw InvalidArgument("/", "bad PGM header");
  }
  if (p.width <= 0 || p.height <= 0 || p.maxval <= 0 || p.maxval > 65535 ||
      static_cast<long long>(p.width) * p.height > scene::kMaxGridCells) {
    throw InvalidArgument("/", "bad PGM size");
  }
  const std::size_t n = static_cast<std::size_t>(p.width) * p.height;
  p.pixels.resize(n);
  if (magic == "P5") {
    ++pos;  // exactly one whitespace byte after maxval
    const std::size_t bpp = p.maxval > 255 ? 2 : 1;
    if (data.size() < pos + n * bpp) throw InvalidArgument("/", "PGM data is truncated");
    for (std::size_t i = 0; i < n; ++i) {
      const auto* b = reinterpret_cast<const unsigned char*>(data.data() + pos + i * bpp);
      p.pixels[i] = bpp == 1 ? b[0] : (b[0] << 8 | b[1]);
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const std::string t = token();
      if (t.empty()) throw InvalidArgument("/", "PGM data is truncated");
      // A decimal sample 0…maxval (found by fuzz_ros_map: std::stoi threw on letters).
      const bool digits = t.size() <= 5 && std::all_of(t.begin(), t.end(), [](unsigned char c) {
                            return std::isdigit(c) != 0;
                          });
      if (!digits || std::stoi(t) > p.maxval)
        throw InvalidArgument("/", "PGM sample " + std::to_string(i) + " is not a number 0…" +
                                       std::to_string(p.maxval));
      p.pixels[i] = std::stoi(t);
    }
  }
  return p;
}

}  // namespace

namespace {

// The map's settings, as map_server reads them (its YAML keys and defaults).
struct MapYaml {
  std::string image;
  double resolution = 0.0;
  double origin_x = 0.0, origin_y = 0.0;
  double occupied_thresh = 0.65, free_thresh = 0.196;
  bool negate = false;
  enum class Mode { Trinary, Scale, Raw } mode = Mode::Trinary;
};

double yaml_number(const YAML::Node& n, const std::string& key) {
  try {
    const double v = n.as<double>();
    if (std::isfinite(v)) return v;
  } catch (const YAML::Exception&) {
  }
  throw InvalidArgument("/", "map yaml '" + key + "' must be a finite number");
}

MapYaml read_map_yaml(const std::string& text) {
  YAML::Node root;
  try {
    root = YAML::Load(text);  // yaml-cpp stops deep nesting (DeepRecursion) itself
  } catch (const YAML::Exception& e) {
    throw InvalidArgument(
        "/", "the map yaml is not YAML (line " + std::to_string(e.mark.line + 1) + ")");
  }
  if (!root.IsMap()) throw InvalidArgument("/", "the map yaml must be a mapping of keys");
  for (const char* key : {"image", "resolution", "origin"}) {
    if (!root[key]) throw InvalidArgument("/", "map yaml lacks '" + std::string(key) + "'");
  }
  MapYaml m;
  if (!root["image"].IsScalar()) throw InvalidArgument("/", "map yaml 'image' must be a file name");
  m.image = root["image"].Scalar();
  m.resolution = yaml_number(root["resolution"], "resolution");
  const YAML::Node origin = root["origin"];
  if (!origin.IsSequence() || origin.size() < 2 || origin.size() > 3)
    throw InvalidArgument("/", "map yaml 'origin' must be [x, y] or [x, y, yaw]");
  m.origin_x = yaml_number(origin[0], "origin");
  m.origin_y = yaml_number(origin[1], "origin");
  if (origin.size() == 3 && yaml_number(origin[2], "origin") != 0.0)
    throw InvalidArgument("/", "rotated map origins (yaw ≠ 0) are not supported");
  if (root["occupied_thresh"])
    m.occupied_thresh = yaml_number(root["occupied_thresh"], "occupied_thresh");
  if (root["free_thresh"]) m.free_thresh = yaml_number(root["free_thresh"], "free_thresh");
  if (root["negate"]) m.negate = yaml_number(root["negate"], "negate") != 0.0;
  if (const YAML::Node mode = root["mode"]) {
    const std::string v = mode.IsScalar() ? mode.Scalar() : "";
    if (v == "trinary")
      m.mode = MapYaml::Mode::Trinary;
    else if (v == "scale")
      m.mode = MapYaml::Mode::Scale;
    else if (v == "raw")
      m.mode = MapYaml::Mode::Raw;
    else
      throw InvalidArgument("/", "map yaml 'mode' must be trinary, scale or raw");
  }
  if (!(m.resolution > 0.0)) throw InvalidArgument("/", "map resolution must be > 0");
  return m;
}

// The image a map names, resolved against the YAML's folder; an absolute name, or one that
// leads out of that folder (.., a symbolic link), is refused before anything is opened.
fs::path contained_image(const std::string& yaml_path, const std::string& image) {
  const fs::path name(image);
  if (image.empty() || name.is_absolute())
    throw InvalidArgument("/", "map yaml 'image' must name a file beside the yaml (got '" +
                                   image.substr(0, 200) + "')");
  std::error_code ec;
  const fs::path folder = fs::weakly_canonical(fs::absolute(yaml_path).parent_path(), ec);
  const fs::path resolved = fs::weakly_canonical(folder / name, ec);
  const auto rel = resolved.lexically_relative(folder);
  if (ec || rel.empty() || *rel.begin() == "..")
    throw InvalidArgument(
        "/", "map yaml 'image' leads out of the yaml's folder ('" + image.substr(0, 200) + "')");
  return resolved;
}

// One pixel as map_server turns it into an occupancy value (0…100, −1 unknown).
std::int8_t occupancy(const MapYaml& m, int pixel, int maxval) {
  if (m.mode == MapYaml::Mode::Raw) return pixel <= 100 ? static_cast<std::int8_t>(pixel) : -1;
  const double v = pixel / static_cast<double>(maxval);
  const double p = m.negate ? v : 1.0 - v;
  if (p > m.occupied_thresh) return 100;
  if (p < m.free_thresh) return 0;
  if (m.mode == MapYaml::Mode::Trinary) return -1;
  const double ratio = (p - m.free_thresh) / (m.occupied_thresh - m.free_thresh);
  return static_cast<std::int8_t>(std::clamp(1.0 + 98.0 * ratio, 1.0, 99.0));
}

}  // namespace

scene::OccupancyGrid load_ros_map(const std::string& yaml_path) {
  const MapYaml m = read_map_yaml(read_file(yaml_path, 1 << 16));
  const Pgm pgm = read_pgm(read_file(contained_image(yaml_path, m.image).string(), 256u << 20));
  scene::OccupancyGrid g;
  g.resolution_m = m.resolution;
  g.origin_x_m = m.origin_x;
  g.origin_y_m = m.origin_y;
  g.width = pgm.width;
  g.height = pgm.height;
  g.cells.resize(pgm.pixels.size());
  for (int r = 0; r < pgm.height; ++r) {
    const int grid_row = pgm.height - 1 - r;
    for (int c = 0; c < pgm.width; ++c) {
      const int pixel = pgm.pixels[static_cast<std::size_t>(r) * pgm.width + c];
      g.cells[static_cast<std::size_t>(grid_row) * pgm.width + c] = occupancy(m, pixel, pgm.maxval);
    }
  }
  return g;
}

ImportReport import_ros_map(Connection& target, const std::string& yaml_path,
                            const std::string& environment, const Eigen::Vector3d& offset) {
  scene::validate_identifier(environment, "/environment");
  auto grid = load_ros_map(yaml_path);
  grid.origin_x_m += offset.x();
  grid.origin_y_m += offset.y();
  Transaction tx(target);
  auto env = get_environment(target, environment).value_or(scene::Environment{});
  env.name = environment;
  env.occupancy = std::move(grid);
  scene::validate_environment(env);
  put_environment(target, env);
  tx.commit();
  ImportReport r;
  r.kind = "ros_map";
  r.environments.push_back(environment);
  return r;
}

}  // namespace asr::storage
