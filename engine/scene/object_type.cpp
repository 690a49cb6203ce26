#include "engine/scene/object_type.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "engine/common/check.hpp"
#include "engine/geometry/pose.hpp"
#include "engine/scene/observation.hpp"

namespace asr::scene {

std::vector<Eigen::Vector3d> default_lines_of_sight() {
  // The axis, then its tilts about x, about y, and about both at once (Rx·Ry).
  const Eigen::Vector3d axis(0.0, 0.0, -1.0);
  const double a = geometry::deg_to_rad(30.0);
  auto tilt = [&](double ax, double ay) {
    const Eigen::Quaterniond r = Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY());
    return Eigen::Vector3d((r * axis).normalized());
  };
  return {axis,       tilt(a, 0),  tilt(-a, 0), tilt(0, a),  tilt(0, -a),
          tilt(a, a), tilt(a, -a), tilt(-a, a), tilt(-a, -a)};
}

std::array<Eigen::Vector3d, 8> cube_corners(double h) {
  std::array<Eigen::Vector3d, 8> c;
  int i = 0;
  for (double x : {-h, h}) {
    for (double y : {-h, h}) {
      for (double z : {-h, h}) c[i++] = Eigen::Vector3d(x, y, z);
    }
  }
  return c;
}

OrientedBox oriented_box(const std::array<Eigen::Vector3d, 8>& corners) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& c : corners) mean += c;
  mean /= 8.0;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& c : corners) scatter += (c - mean) * (c - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  OrientedBox box;
  box.center = mean;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d axis = eig.eigenvectors().col(k);
    double lo = 0.0, hi = 0.0;
    for (const auto& c : corners) {
      lo = std::min(lo, axis.dot(c - mean));
      hi = std::max(hi, axis.dot(c - mean));
    }
    box.center += axis * (lo + hi) / 2;  // centred between the extreme corners
    box.half_axes.col(k) = axis * (hi - lo) / 2;
  }
  return box;
}

std::vector<Eigen::Vector3d> ObjectTypeInfo::effective_lines_of_sight() const {
  return lines_of_sight ? *lines_of_sight : default_lines_of_sight();
}

std::array<Eigen::Vector3d, 8> ObjectTypeInfo::effective_bounding_box(double half) const {
  return bounding_box ? *bounding_box : cube_corners(half);
}

void validate_object_type(ObjectTypeInfo& info, const std::string& base) {
  validate_identifier(info.type, base + "/type");
  ASR_REQUIRE(info.type.find(kSubIsmMarker) == std::string::npos, base + "/type",
              "object types must not contain '_sub' (reserved for sub-ISM names)");
  if (info.lines_of_sight) {
    auto& lines = *info.lines_of_sight;
    ASR_REQUIRE(!lines.empty(), base + "/lines_of_sight", "must hold at least one line");
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const std::string p = base + "/lines_of_sight/" + std::to_string(i);
      ASR_REQUIRE(lines[i].allFinite(), p, "must be finite");
      ASR_REQUIRE(lines[i].norm() > 1e-9, p, "must not be a zero vector");
      lines[i].normalize();
    }
  }
  if (info.bounding_box) {
    for (std::size_t i = 0; i < 8; ++i) {
      ASR_REQUIRE((*info.bounding_box)[i].allFinite(), base + "/bounding_box/" + std::to_string(i),
                  "must be finite");
    }
  }
  ASR_REQUIRE(std::isfinite(info.detection_seconds) && info.detection_seconds > 0.0 &&
                  info.detection_seconds <= 86400.0,
              base + "/detection_seconds", "must be > 0 and at most a day (86400 s)");
}

}  // namespace asr::scene
