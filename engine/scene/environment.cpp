#include "engine/scene/environment.hpp"

#include <cmath>

#include "engine/common/check.hpp"
#include "engine/scene/observation.hpp"

namespace asr::scene {

std::optional<int> OccupancyGrid::value_at(double x, double y) const {
  const double cx = std::floor((x - origin_x_m) / resolution_m);
  const double cy = std::floor((y - origin_y_m) / resolution_m);
  if (!(cx >= 0 && cy >= 0 && cx < width && cy < height)) return std::nullopt;
  return cells[static_cast<std::size_t>(cy) * static_cast<std::size_t>(width) +
               static_cast<std::size_t>(cx)];
}

void validate_environment(const Environment& env) {
  validate_identifier(env.name, "/name");
  if (env.occupancy) {
    const auto& g = *env.occupancy;
    using geometry::kMaxCoordinateM;
    ASR_REQUIRE(std::isfinite(g.resolution_m) && g.resolution_m >= kMinGridResolutionM &&
                    g.resolution_m <= kMaxGridResolutionM,
                "/occupancy_grid/resolution", "must be in [0.001, 10] metres per cell");
    ASR_REQUIRE(std::abs(g.origin_x_m) <= kMaxCoordinateM, "/occupancy_grid/origin/0",
                "must be within ±1000 m");
    ASR_REQUIRE(std::abs(g.origin_y_m) <= kMaxCoordinateM, "/occupancy_grid/origin/1",
                "must be within ±1000 m");
    ASR_REQUIRE(g.width > 0, "/occupancy_grid/width", "must be > 0");
    ASR_REQUIRE(g.height > 0, "/occupancy_grid/height", "must be > 0");
    // The whole map within the world's bounds (its far corner too).
    ASR_REQUIRE(std::abs(g.origin_x_m + g.width * g.resolution_m) <= kMaxCoordinateM,
                "/occupancy_grid/width",
                "the map must end within ±1000 m (origin + width × resolution)");
    ASR_REQUIRE(std::abs(g.origin_y_m + g.height * g.resolution_m) <= kMaxCoordinateM,
                "/occupancy_grid/height",
                "the map must end within ±1000 m (origin + height × resolution)");
    ASR_REQUIRE(static_cast<long long>(g.width) * g.height <= kMaxGridCells, "/occupancy_grid",
                "grid has more than 16777216 cells");
    ASR_REQUIRE(g.cells.size() == static_cast<std::size_t>(g.width) * g.height,
                "/occupancy_grid/cells", "must hold width × height values");
    for (std::size_t i = 0; i < g.cells.size(); ++i) {
      ASR_REQUIRE(g.cells[i] >= -1 && g.cells[i] <= 100,
                  "/occupancy_grid/cells/" + std::to_string(i), "must be −1 or in 0…100");
    }
  }
  for (std::size_t i = 0; i < env.furniture.size(); ++i) {
    const auto& f = env.furniture[i];
    const std::string p = "/furniture/" + std::to_string(i);
    validate_identifier(f.name, p + "/name");
    ASR_REQUIRE(f.pose.position.allFinite() &&
                    f.pose.position.cwiseAbs().maxCoeff() <= geometry::kMaxCoordinateM,
                p + "/pose/position", "must be within ±1000 m");
    ASR_REQUIRE(f.half_extents_m.allFinite() && (f.half_extents_m.array() >= 0.0).all() &&
                    f.half_extents_m.maxCoeff() <= geometry::kMaxCoordinateM,
                p + "/half_extents", "must be in [0, 1000] m");
  }
  for (std::size_t i = 0; i < env.objects.size(); ++i) {
    const auto& o = env.objects[i];
    const std::string p = "/objects/" + std::to_string(i);
    validate_identifier(o.type, p + "/type");
    ASR_REQUIRE(o.type.find(kSubIsmMarker) == std::string::npos, p + "/type",
                "object types must not contain '_sub'");
    ASR_REQUIRE(o.pose.position.allFinite() &&
                    o.pose.position.cwiseAbs().maxCoeff() <= geometry::kMaxCoordinateM,
                p + "/pose/position", "must be within ±1000 m");
  }
}

}  // namespace asr::scene
