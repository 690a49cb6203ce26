#pragma once
// Where the planner looks (ALGORITHMS.md §6.8; seed Algorithm 23): the search area around the
// predictions, the camera positions of a hexagonal grid over it, and the golden-angle spiral of
// orientations.
#include <Eigen/Dense>
#include <functional>
#include <optional>
#include <stop_token>
#include <vector>

#include "engine/nbv/planner.hpp"

namespace asr::nbv {

// R0 of the first step: the predictions' xy bounding box grown by `grow`, clipped to the map.
struct SearchArea {
  Eigen::Vector2d lo, hi;
  // L: the Chebyshev distance from the first alignment point to the area's farthest corner.
  double half_extent = 0.0;
};
// nullopt if the area lies outside the map.
std::optional<SearchArea> search_area(const std::vector<NbvPrediction>& predictions, double grow,
                                      const scene::CostGrid* grid, const Eigen::Vector2d& a0);

// The golden-angle spiral orientations kept within the tilt limits (§6.8).
std::vector<Eigen::Quaterniond> spiral_orientations(int samples, double tilt_min_rad,
                                                    double tilt_max_rad);

// The alignment point a and the top and bottom corners of a pointy-top hexagonal tiling of
// circumradius r with one hexagon centred on a, within Chebyshev distance `half_extent` of a,
// that `keep` accepts; a first, then row by row.
std::vector<Eigen::Vector2d> hex_positions(const Eigen::Vector2d& a, double r, double half_extent,
                                           const std::function<bool(const Eigen::Vector2d&)>& keep,
                                           const std::stop_token& stop);

}  // namespace asr::nbv
