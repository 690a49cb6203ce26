#include "engine/nbv/orientation_table.hpp"

#include <algorithm>
#include <cmath>
#include <list>
#include <mutex>

#include "engine/common/error.hpp"
#include "engine/geometry/kernel.hpp"
#include "engine/nbv/candidates.hpp"

namespace asr::nbv {

using geometry::angle_between;
using geometry::kPi;

namespace {
constexpr int kFaceCells = OrientationTable::kFaceCells;
constexpr std::size_t kCells = static_cast<std::size_t>(6) * kFaceCells * kFaceCells;

// The direction through (u, v) ∈ [−1, 1]² of a face: 0/1 = ±x, 2/3 = ±y, 4/5 = ±z.
Eigen::Vector3d face_direction(int face, double u, double v) {
  const double s = face % 2 == 0 ? 1.0 : -1.0;
  switch (face / 2) {
    case 0:
      return Eigen::Vector3d(s, u, v).normalized();
    case 1:
      return Eigen::Vector3d(u, s, v).normalized();
    default:
      return Eigen::Vector3d(u, v, s).normalized();
  }
}

double edge(int i) {
  return -1.0 + 2.0 * i / kFaceCells;
}

// The centre direction of cell (i, j) of a face.
Eigen::Vector3d centre_of(int face, int i, int j) {
  return face_direction(face, (edge(i) + edge(i + 1)) / 2, (edge(j) + edge(j + 1)) / 2);
}
}  // namespace

OrientationTable::OrientationTable(std::vector<Eigen::Quaterniond> orientations, double cone_rad,
                                   const std::stop_token& stop)
    : orientations_(std::move(orientations)), cone_(cone_rad) {
  for (const auto& q : orientations_) {
    const Eigen::Matrix3d R = q.toRotationMatrix();
    frames_.push_back(Frame{R.col(0), R.col(1), R.col(2)});
  }
  // A cell lists the orientations within the cone plus the cell's angular radius (its farthest
  // corner) of its centre.
  offsets_.reserve(kCells + 1);
  offsets_.push_back(0);
  for (int f = 0; f < 6; ++f) {
    for (int i = 0; i < kFaceCells; ++i) {
      stop_if_requested(stop);
      for (int j = 0; j < kFaceCells; ++j) {
        const Eigen::Vector3d centre = centre_of(f, i, j);
        double radius = 0.0;
        for (int ci : {i, i + 1})
          for (int cj : {j, j + 1})
            radius = std::max(radius, angle_between(centre, face_direction(f, edge(ci), edge(cj))));
        cell_radius_ = std::max(cell_radius_, radius + 1e-9);
        if (!lists_cells_) continue;
        const double cos_margin = std::cos(std::min(kPi, cone_ + radius + 1e-9));
        for (std::size_t k = 0; k < frames_.size(); ++k) {
          if (frames_[k].axis.dot(centre) > cos_margin) members_.push_back(static_cast<int>(k));
        }
        offsets_.push_back(members_.size());
        if (members_.size() > kMaxListed) lists_cells_ = false;
      }
    }
  }
  if (!lists_cells_) {  // every cell lists every orientation: one list, shared
    offsets_.clear();
    members_.clear();
    members_.shrink_to_fit();
    for (std::size_t k = 0; k < frames_.size(); ++k) members_.push_back(static_cast<int>(k));
  }
}

Eigen::Vector3d OrientationTable::cell_centre(std::size_t c) const {
  const int f = static_cast<int>(c / (kFaceCells * kFaceCells));
  const int i = static_cast<int>((c / kFaceCells) % kFaceCells),
            j = static_cast<int>(c % kFaceCells);
  return centre_of(f, i, j);
}

std::size_t OrientationTable::bytes() const {
  return sizeof(*this) + orientations_.size() * (sizeof(Eigen::Quaterniond) + sizeof(Frame)) +
         offsets_.size() * sizeof(std::size_t) + members_.size() * sizeof(int);
}

namespace {
// What a table is built from (validated, finite), compared exactly.
struct TableKey {
  int samples;
  double tilt_min, tilt_max, cone;
  bool operator==(const TableKey&) const = default;
};

// The tables kept for sharing, most recently used first, at most kSharedBytes in all.
struct SharedTables {
  std::mutex mutex;
  std::list<std::pair<TableKey, std::shared_ptr<const OrientationTable>>> kept;
  std::size_t bytes = 0;
};
SharedTables& shared_tables() {
  static SharedTables tables;
  return tables;
}
}  // namespace

std::shared_ptr<const OrientationTable> OrientationTable::shared(const NbvParameters& p,
                                                                 const std::stop_token& stop) {
  return shared_widened(p, 0.0, stop);
}

std::shared_ptr<const OrientationTable> OrientationTable::shared_widened(
    const NbvParameters& p, double widen_rad, const std::stop_token& stop) {
  const TableKey key{p.orientation_samples, p.robot.tilt_min_rad, p.robot.tilt_max_rad,
                     p.ua_cone_rad() + widen_rad};
  SharedTables& s = shared_tables();
  {
    std::lock_guard lock(s.mutex);
    for (auto it = s.kept.begin(); it != s.kept.end(); ++it) {
      if (it->first == key) {
        s.kept.splice(s.kept.begin(), s.kept, it);
        return it->second;
      }
    }
  }
  // Built outside the lock: two plans that miss at once each build one, the same.
  auto table = std::make_shared<const OrientationTable>(
      spiral_orientations(key.samples, key.tilt_min, key.tilt_max), key.cone, stop);
  const std::size_t bytes = table->bytes();
  if (bytes > kSharedBytes) return table;
  std::lock_guard lock(s.mutex);
  for (const auto& [k, t] : s.kept)
    if (k == key) return t;  // another plan built it meanwhile
  s.kept.emplace_front(key, table);
  s.bytes += bytes;
  while (s.bytes > kSharedBytes) {
    s.bytes -= s.kept.back().second->bytes();
    s.kept.pop_back();
  }
  return table;
}

std::size_t OrientationTable::shared_bytes_kept() {
  SharedTables& s = shared_tables();
  std::lock_guard lock(s.mutex);
  return s.bytes;
}

}  // namespace asr::nbv
