#pragma once
// The camera frustum and the one test of whether a point or a box lies inside it (seen by the
// left, right or both cameras of the stereo head): the planner, the invalidation, the coverage
// search and the simulator all call it.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "engine/geometry/pose.hpp"

namespace asr::geometry {

enum class FrustumMode { Intersection, Left, Right, Union };

// Whether a point seen (or not) by the left and right cameras counts as seen in this mode.
inline bool seen_by(FrustumMode mode, bool left, bool right) {
  switch (mode) {
    case FrustumMode::Intersection:
      return left && right;
    case FrustumMode::Left:
      return left;
    case FrustumMode::Right:
      return right;
    case FrustumMode::Union:
      return left || right;
  }
  return left && right;
}

struct Frustum {
  double fovx_rad = geometry::deg_to_rad(30.0);
  double fovy_rad = geometry::deg_to_rad(20.0);
  double ncp_m = 0.4;
  double fcp_m = 1.5;
  // See FrustumPlanes::room (which computes the trigonometry once for many tests).
  double room(const Eigen::Vector3d& x) const;
  // x lies inside with at least `margin` to every border (a sphere of that radius fits).
  bool contains(const Eigen::Vector3d& x, double margin = 0.0) const { return room(x) >= margin; }
};

// The six planes of a frustum, for repeated tests. The one frustum test of the project: the
// planner, the invalidation, the coverage search and the simulator all use it.
class FrustumPlanes {
 public:
  explicit FrustumPlanes(const Frustum& f)
      : ncp_(f.ncp_m),
        fcp_(f.fcp_m),
        sx_(std::sin(f.fovx_rad / 2)),
        cx_(std::cos(f.fovx_rad / 2)),
        sy_(std::sin(f.fovy_rad / 2)),
        cy_(std::cos(f.fovy_rad / 2)) {}
  // How far x (in a camera's view frame: x forward, y left, z up) lies inside: the smallest
  // distance to the near and far planes and to the four side planes; negative outside. With
  // `half_axes` (a box centred at x, its half-edge vectors as columns, same frame) each plane's
  // distance is reduced by the box's extent along the plane's normal, so room ≥ 0 iff the whole
  // box is inside.
  double room(const Eigen::Vector3d& x) const {
    return std::min({x.x() - ncp_, fcp_ - x.x(), x.x() * sx_ - std::abs(x.y()) * cx_,
                     x.x() * sy_ - std::abs(x.z()) * cy_});
  }
  // Whether x, in the frame of a view whose two cameras sit at ±half_baseline along its y axis,
  // lies inside the frusta `mode` asks for: seen_by(mode, room(x − b) ≥ 0, room(x + b) ≥ 0) with
  // b = (0, half_baseline, 0), each plane the two cameras share (near, far, top, bottom) tested
  // once. The planner's test for every orientation of every prediction.
  bool stereo_contains(const Eigen::Vector3d& x, double half_baseline, FrustumMode mode) const {
    if (x.x() - ncp_ < 0 || fcp_ - x.x() < 0 || x.x() * sy_ - std::abs(x.z()) * cy_ < 0)
      return false;
    const double side = x.x() * sx_;
    return seen_by(mode, side - std::abs(x.y() - half_baseline) * cx_ >= 0,
                   side - std::abs(x.y() + half_baseline) * cx_ >= 0);
  }
  double room(const Eigen::Vector3d& x, const Eigen::Matrix3d& half_axes) const {
    // Extent of the box along the inward normal n of a plane: Σ_k |n·b_k|.
    auto extent = [&half_axes](double nx, double ny, double nz) {
      return (nx * half_axes.row(0) + ny * half_axes.row(1) + nz * half_axes.row(2))
          .cwiseAbs()
          .sum();
    };
    const double depth_extent = half_axes.row(0).cwiseAbs().sum();
    return std::min({x.x() - ncp_ - depth_extent, fcp_ - x.x() - depth_extent,
                     x.x() * sx_ - x.y() * cx_ - extent(sx_, -cx_, 0),
                     x.x() * sx_ + x.y() * cx_ - extent(sx_, cx_, 0),
                     x.x() * sy_ - x.z() * cy_ - extent(sy_, 0, -cy_),
                     x.x() * sy_ + x.z() * cy_ - extent(sy_, 0, cy_)});
  }

 private:
  double ncp_, fcp_, sx_, cx_, sy_, cy_;
};

inline double Frustum::room(const Eigen::Vector3d& x) const {
  return FrustumPlanes(*this).room(x);
}

}  // namespace asr::geometry
