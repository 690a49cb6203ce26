#pragma once
// A room the robot searches: a 2D occupancy grid (ROS OccupancyGrid conventions), furniture
// boxes and — for the simulated robot — the true object placements.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/geometry/pose.hpp"

namespace asr::scene {

// Cell values: 0 (free) … 100 (occupied), −1 unknown. Row-major, row 0 at origin y (the
// bottom of the map), column 0 at origin x; cell (r, c) covers
// [ox + c·res, ox + (c+1)·res) × [oy + r·res, oy + (r+1)·res).
struct OccupancyGrid {
  double resolution_m = 0.05;
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
  int width = 0;
  int height = 0;
  std::vector<std::int8_t> cells;

  // The cell value at a world position; nullopt outside the grid.
  std::optional<int> value_at(double x_m, double y_m) const;
};

struct FurnitureBox {
  std::string name;
  geometry::Pose pose;  // centre of the box
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();
};

struct ObjectPlacement {
  std::string type;
  std::string instance_id;
  geometry::Pose pose;
  std::string mesh;  // informational
};

struct Environment {
  std::string name;
  std::optional<OccupancyGrid> occupancy;
  std::vector<FurnitureBox> furniture;
  std::vector<ObjectPlacement> objects;
};

// Limits that keep one environment storable and servable; every map lies within
// geometry::kMaxCoordinateM of the origin.
constexpr int kMaxGridCells = 16 * 1024 * 1024;
constexpr double kMinGridResolutionM = 0.001;
constexpr double kMaxGridResolutionM = 10.0;

// Throws InvalidArgument naming the bad field (pointers relative to the environment body).
void validate_environment(const Environment& env);

}  // namespace asr::scene
