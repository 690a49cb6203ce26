#pragma once
// Cost grids (inflated occupancy, ALGORITHMS.md §6.8) per environment and inflation settings,
// reused while the stored environment is unchanged. Thread-safe.
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>

#include "engine/nbv/planner.hpp"
#include "storage/database.hpp"

namespace asr::server {

class CostGridCache {
 public:
  // nullptr if the environment has no occupancy grid; one the database lacks, named by the
  // request at `pointer`, is an InvalidArgument there (require_environment_reference).
  std::shared_ptr<const scene::CostGrid> get(storage::Database& db, const std::string& name,
                                             const nbv::NbvParameters& p,
                                             const std::string& pointer);

 private:
  using Key = std::tuple<std::string, std::int64_t, int, double, double>;
  std::mutex mutex_;
  std::map<Key, std::shared_ptr<const scene::CostGrid>> grids_;
};

}  // namespace asr::server
