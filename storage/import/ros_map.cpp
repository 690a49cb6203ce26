// Import of ROS map_server maps: a YAML file naming a PGM image, its resolution, origin and
// thresholds. Pixels become occupancy values as map_server does (trinary mode): with
// p = (255 − v)/255 (or v/255 when negated), p > occupied_thresh → 100, p < free_thresh → 0,
// else −1 (unknown). Image row 0 is the top of the map; grid row 0 is the bottom.
#include <algorithm>
#include <cctype>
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

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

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

scene::OccupancyGrid load_ros_map(const std::string& yaml_path) {
  const std::string yaml = read_file(yaml_path, 1 << 16);
  std::map<std::string, std::string> kv;
  std::istringstream in(yaml);
  std::string line;
  while (std::getline(in, line)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    kv[trim(line.substr(0, colon))] = trim(line.substr(colon + 1));
  }
  for (const char* key : {"image", "resolution", "origin"}) {
    if (!kv.count(key)) throw InvalidArgument("/", "map yaml lacks '" + std::string(key) + "'");
  }
  auto number = [&](const std::string& key, double fallback) {
    if (!kv.count(key)) return fallback;
    const auto v = parse_numbers(kv[key], "", "map yaml '" + key + "'");
    if (v.size() != 1) throw InvalidArgument("/", "map yaml '" + key + "' must be one number");
    return v[0];
  };
  const double resolution = number("resolution", 0.0);
  const double occupied = number("occupied_thresh", 0.65);
  const double free_t = number("free_thresh", 0.196);
  const bool negate = number("negate", 0.0) != 0.0;
  std::string origin = kv["origin"];
  if (origin.size() >= 2 && origin.front() == '[' && origin.back() == ']') {
    origin = origin.substr(1, origin.size() - 2);
  }
  const auto o = parse_numbers(origin, ",", "map yaml 'origin'");
  if (o.size() < 2) throw InvalidArgument("/", "map yaml 'origin' needs x and y");
  if (o.size() == 3 && o[2] != 0.0) {
    throw InvalidArgument("/", "rotated map origins (yaw ≠ 0) are not supported");
  }
  std::string image = kv["image"];
  if (image.size() >= 2 && (image.front() == '"' || image.front() == '\'')) {
    image = image.substr(1, image.size() - 2);
  }
  fs::path image_path(image);
  if (image_path.is_relative()) image_path = fs::path(yaml_path).parent_path() / image_path;
  const Pgm pgm = read_pgm(read_file(image_path.string(), 256u << 20));

  scene::OccupancyGrid g;
  g.resolution_m = resolution;
  g.origin_x_m = o[0];
  g.origin_y_m = o[1];
  g.width = pgm.width;
  g.height = pgm.height;
  g.cells.resize(pgm.pixels.size());
  for (int r = 0; r < pgm.height; ++r) {
    const int grid_row = pgm.height - 1 - r;
    for (int c = 0; c < pgm.width; ++c) {
      const double v =
          pgm.pixels[static_cast<std::size_t>(r) * pgm.width + c] / static_cast<double>(pgm.maxval);
      const double p = negate ? v : 1.0 - v;
      const std::int8_t cell = p > occupied ? 100 : (p < free_t ? 0 : -1);
      g.cells[static_cast<std::size_t>(grid_row) * pgm.width + c] = cell;
    }
  }
  if (!(resolution > 0.0)) throw InvalidArgument("/", "map resolution must be > 0");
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
