#pragma once
// Object type metadata (ALGORITHMS.md §1.4): lines of sight and bounding box in the object
// frame, detection time. Missing fields fall back to documented defaults.
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace asr::scene {

constexpr double kDefaultDetectionSeconds = 3.0;
constexpr double kDefaultBoxHalfExtentM = 0.05;
// The axis a rotation-invariant type is symmetric about, in its object frame: y, as in the asr-ros
// object database (the lines of sight of its cups and plates are symmetric about y).
inline const Eigen::Vector3d kSymmetryAxis = Eigen::Vector3d::UnitY();

struct ObjectTypeInfo {
  std::string type;
  // Unit vectors in the object frame, each pointing from the object towards a direction it
  // is detectable from. Empty optional = use the default nine lines.
  std::optional<std::vector<Eigen::Vector3d>> lines_of_sight;
  // The 8 corners in the object frame. Empty optional = default cube.
  std::optional<std::array<Eigen::Vector3d, 8>> bounding_box;
  double detection_seconds = kDefaultDetectionSeconds;
  std::string mesh;  // informational URI
  bool rotation_invariant = false;

  // The effective values (given or default).
  std::vector<Eigen::Vector3d> effective_lines_of_sight() const;
  std::array<Eigen::Vector3d, 8> effective_bounding_box(
      double default_half_extent_m = kDefaultBoxHalfExtentM) const;
};

// An oriented box in the object frame: centre + R·diag(h)·u for u in [−1, 1]³. The columns of
// `half_axes` are the box's three half-edge vectors (R·diag(h)).
struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d half_axes = Eigen::Matrix3d::Zero();
};

// The box spanned by 8 corners: its axes are the principal axes of the corners (exact for the
// corners of a box in any order and orientation), its half extents the largest projections, so
// that it holds all eight corners.
OrientedBox oriented_box(const std::array<Eigen::Vector3d, 8>& corners);

// (0,0,−1) plus that axis tilted by ±30° about x, about y and about both (9 unit vectors).
std::vector<Eigen::Vector3d> default_lines_of_sight();

// The 8 corners of an axis-aligned cube of the given half extent, centred at the origin.
std::array<Eigen::Vector3d, 8> cube_corners(double half_extent_m);

// Throws InvalidArgument for an invalid name, non-unit-able or non-finite lines (zero vectors),
// non-finite corners, or a detection time that is not finite and > 0. Lines are normalized.
void validate_object_type(ObjectTypeInfo& info, const std::string& base_pointer);

}  // namespace asr::scene
