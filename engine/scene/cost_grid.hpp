#pragma once
// The occupancy grid inflated for the robot footprint: where the robot may stand. Built once
// per map and parameters, read by the planner, the coverage search, the simulator and sessions.
#include "engine/scene/environment.hpp"

namespace asr::scene {

// The occupancy grid inflated for the robot footprint (§6.8): cells within the robot radius of
// an obstacle are 100, falling linearly from 99 to 1 out to the inflation radius; unknown −1.
class CostGrid {
 public:
  CostGrid(const OccupancyGrid& occupancy, int obstacle_threshold, double robot_radius_m,
           double inflation_m);
  // −1 outside the map or unknown.
  int value_at(double x, double y) const;
  // Whether the robot may stand at (x, y): a known cell of cost at most `occupancy_threshold`.
  bool standable(double x, double y, int occupancy_threshold) const {
    const int v = value_at(x, y);
    return v >= 0 && v <= occupancy_threshold;
  }
  // The occupancy value the grid was built from (0…100, −1 unknown or outside the map).
  int occupancy_at(double x, double y) const;
  const OccupancyGrid& occupancy() const { return occupancy_; }
  double min_x() const { return grid_.origin_x_m; }
  double min_y() const { return grid_.origin_y_m; }
  double max_x() const { return grid_.origin_x_m + grid_.width * grid_.resolution_m; }
  double max_y() const { return grid_.origin_y_m + grid_.height * grid_.resolution_m; }

 private:
  OccupancyGrid occupancy_;
  OccupancyGrid grid_;
};

}  // namespace asr::scene
