#include "server/service/cost_grid_cache.hpp"

#include "engine/common/error.hpp"
#include "server/service/references.hpp"
#include "storage/environment_store.hpp"

namespace asr::server {

std::shared_ptr<const scene::CostGrid> CostGridCache::get(storage::Database& db,
                                                          const std::string& name,
                                                          const nbv::NbvParameters& p,
                                                          const std::string& pointer) {
  auto c = db.acquire();
  storage::Transaction tx(*c, storage::Transaction::Kind::Read);
  const auto version = storage::environment_version(*c, name);
  if (!version) require_environment_reference(*c, name, pointer);  // throws
  const Key key{name, *version, p.occupancy_threshold, p.robot_radius_m, p.inflation_m};
  {
    std::lock_guard lock(mutex_);
    auto it = grids_.find(key);
    if (it != grids_.end()) return it->second;
  }
  auto env = storage::get_environment(*c, name);
  if (!env->occupancy) return nullptr;
  auto grid = std::make_shared<const scene::CostGrid>(*env->occupancy, p.occupancy_threshold,
                                                      p.robot_radius_m, p.inflation_m);
  std::lock_guard lock(mutex_);
  if (grids_.size() > 16) grids_.clear();  // a handful of rooms at a time
  grids_[key] = grid;
  return grid;
}

}  // namespace asr::server
