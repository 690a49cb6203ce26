#include "engine/nbv/candidates.hpp"

#include <cmath>
#include <limits>

#include "engine/common/error.hpp"

namespace asr::nbv {

using geometry::kPi;

std::optional<SearchArea> search_area(const std::vector<NbvPrediction>& predictions, double grow,
                                      const scene::CostGrid* grid, const Eigen::Vector2d& a0) {
  SearchArea area;
  area.lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  area.hi = -area.lo;
  for (const auto& pr : predictions) {
    area.lo = area.lo.cwiseMin(pr.position.head<2>());
    area.hi = area.hi.cwiseMax(pr.position.head<2>());
  }
  area.lo.array() -= grow;
  area.hi.array() += grow;
  if (grid) {
    area.lo = area.lo.cwiseMax(Eigen::Vector2d(grid->min_x(), grid->min_y()));
    area.hi = area.hi.cwiseMin(Eigen::Vector2d(grid->max_x(), grid->max_y()));
  }
  if ((area.hi.array() < area.lo.array()).any()) return std::nullopt;
  const auto& lo = area.lo;
  const auto& hi = area.hi;
  for (const Eigen::Vector2d& corner :
       {lo, hi, Eigen::Vector2d(lo.x(), hi.y()), Eigen::Vector2d(hi.x(), lo.y())}) {
    area.half_extent = std::max(area.half_extent, (corner - a0).cwiseAbs().maxCoeff());
  }
  return area;
}

std::vector<Eigen::Vector2d> hex_positions(const Eigen::Vector2d& a, double r, double half_extent,
                                           const std::function<bool(const Eigen::Vector2d&)>& keep,
                                           const std::stop_token& stop) {
  std::vector<Eigen::Vector2d> out;
  const auto within = [&](const Eigen::Vector2d& xy) {
    return (xy - a).cwiseAbs().maxCoeff() <= half_extent + 1e-12 && keep(xy);
  };
  if (within(a)) out.push_back(a);
  const double dx = std::sqrt(3.0) * r, dy = 1.5 * r;
  const long long nj = static_cast<long long>(std::ceil(half_extent / dy)) + 1;
  const long long ni = static_cast<long long>(std::ceil(half_extent / dx)) + 1;
  for (long long j = -nj; j <= nj; ++j) {
    const double shift = (j % 2 != 0) ? dx / 2 : 0.0;
    for (long long i = -ni; i <= ni; ++i) {
      if ((i & 1023) == 0) stop_if_requested(stop);
      const Eigen::Vector2d centre(a.x() + i * dx + shift, a.y() + j * dy);
      for (double sign : {1.0, -1.0}) {
        const Eigen::Vector2d corner(centre.x(), centre.y() + sign * r);
        if (within(corner)) out.push_back(corner);
      }
    }
  }
  return out;
}

std::vector<Eigen::Quaterniond> spiral_orientations(int samples, double tilt_min, double tilt_max) {
  std::vector<Eigen::Quaterniond> out;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  const double N = samples;
  for (int k = 0; k < samples; ++k) {
    const double z = 1.0 - 1.0 / N - 2.0 * k / N;
    const double lambda = k * golden;
    const double rxy = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double el = std::asin(z);
    if (el < tilt_min - 1e-12 || el > tilt_max + 1e-12) continue;
    const double az = std::atan2(rxy * std::sin(lambda), rxy * std::cos(lambda));
    out.push_back(Eigen::Quaterniond(Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) *
                                     Eigen::AngleAxisd(-el, Eigen::Vector3d::UnitY())));
  }
  return out;
}

}  // namespace asr::nbv
