#pragma once
// The orientations a plan samples at every camera position, with a cube map of directions over
// them (ALGORITHMS.md as built, "Rating a position"): each cell of the cube lists the
// orientations whose axis may lie within the u_a cone of a direction in the cell. The table
// depends on the orientation samples, the tilt range and the cone alone — not on the
// predictions — so every plan with the same parameters shares one (OrientationTable::shared):
// a session's steps build it once instead of at every step.
#include <Eigen/Dense>
#include <algorithm>
#include <cstddef>
#include <memory>
#include <span>
#include <stop_token>
#include <vector>

#include "engine/nbv/planner.hpp"

namespace asr::nbv {

class OrientationTable {
 public:
  // The table over `orientations` for a u_a cone of half angle `cone_rad`; throws Cancelled once
  // `stop` is requested (a client's 100,000 samples take seconds).
  OrientationTable(std::vector<Eigen::Quaterniond> orientations, double cone_rad,
                   const std::stop_token& stop = {});

  // The table of the spiral orientations (candidates.hpp) within the tilt limits of `p`, for the
  // cone of its frustum: built once for each set of these parameters and kept while a plan holds
  // it or while it is among the last few built (kSharedBytes in all).
  static std::shared_ptr<const OrientationTable> shared(const NbvParameters& p,
                                                        const std::stop_token& stop = {});
  // The same orientations listed for a cone `widen_rad` wider than p's (ViewRater's bounds of
  // groups of predictions, whose directions spread by up to that angle), shared the same way.
  static std::shared_ptr<const OrientationTable> shared_widened(const NbvParameters& p,
                                                                double widen_rad,
                                                                const std::stop_token& stop = {});
  static constexpr std::size_t kSharedBytes = 64u << 20;
  // The bytes of the tables the process keeps for sharing (for tests of the bound).
  static std::size_t shared_bytes_kept();

  const std::vector<Eigen::Quaterniond>& orientations() const { return orientations_; }
  // An orientation's frame: its view axis (x), y and z, together for the rating's many reads.
  struct Frame {
    Eigen::Vector3d axis, y, z;
  };
  const Frame& frame(std::size_t k) const { return frames_[k]; }
  const Eigen::Vector3d& axis(std::size_t k) const { return frames_[k].axis; }
  double cone() const { return cone_; }

  // Each face of the cube around the camera is split into kFaceCells × kFaceCells cells (≤ 1.7°
  // across).
  static constexpr int kFaceCells = 48;
  // The cube-map cell of a unit direction, found from its components alone.
  std::size_t direction_cell(const Eigen::Vector3d& unit) const;
  Eigen::Vector3d cell_centre(std::size_t cell) const;
  // The orientations whose axis may lie within the cone of a direction in the cell, in order:
  // every orientation if the lists would hold more than kMaxListed entries (many samples and a
  // wide cone: 100,000 samples and a 179° field of view would list 1.5 GB).
  std::span<const int> within_cone(std::size_t cell) const {
    if (!lists_cells_) return {members_.data(), members_.size()};
    return {members_.data() + offsets_[cell], members_.data() + offsets_[cell + 1]};
  }
  static constexpr std::size_t kMaxListed = std::size_t{1} << 24;  // 64 MB
  bool lists_cells() const { return lists_cells_; }
  // The angular radius of a cube-map cell (its centre to its farthest corner, and a margin).
  double cell_radius() const { return cell_radius_; }
  std::size_t bytes() const;

 private:
  std::vector<Eigen::Quaterniond> orientations_;
  std::vector<Frame> frames_;
  double cone_ = 0.0;
  std::vector<std::size_t> offsets_;  // per cell, into members_ (one more than cells)
  std::vector<int> members_;
  bool lists_cells_ = true;
  double cell_radius_ = 0.0;
};

// Inline: called for every prediction a plan rates at every position.
inline std::size_t OrientationTable::direction_cell(const Eigen::Vector3d& d) const {
  const Eigen::Vector3d a = d.cwiseAbs();
  int face;
  double m, u, v;
  if (a.x() >= a.y() && a.x() >= a.z()) {
    face = d.x() > 0 ? 0 : 1, m = a.x(), u = d.y(), v = d.z();
  } else if (a.y() >= a.z()) {
    face = d.y() > 0 ? 2 : 3, m = a.y(), u = d.x(), v = d.z();
  } else {
    face = d.z() > 0 ? 4 : 5, m = a.z(), u = d.x(), v = d.y();
  }
  // A direction on a cell's border may land in either cell: each lists its cone with a margin.
  const double scale = 0.5 * kFaceCells / m;
  const auto index = [scale](double t) {
    return static_cast<std::size_t>(
        std::clamp(static_cast<int>(t * scale + 0.5 * kFaceCells), 0, kFaceCells - 1));
  };
  return (static_cast<std::size_t>(face) * kFaceCells + index(u)) * kFaceCells + index(v);
}

}  // namespace asr::nbv
