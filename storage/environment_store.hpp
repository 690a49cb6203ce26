#pragma once
// Environments (occupancy grid, furniture, simulated object placements) in SQLite.
// Functions run inside the caller's transaction.
#include <optional>
#include <string>
#include <vector>

#include "engine/scene/environment.hpp"
#include "storage/connection.hpp"

namespace asr::storage {

struct EnvironmentSummary {
  std::string name;
  std::string created_at;
  bool has_occupancy_grid = false;
  int grid_width = 0;
  int grid_height = 0;
  double grid_resolution = 0.0;
  int furniture = 0;
  int objects = 0;
};

// Inserts or replaces the environment. Returns true if it was new.
bool put_environment(Connection& c, const scene::Environment& env);
std::optional<scene::Environment> get_environment(Connection& c, const std::string& name);
std::vector<EnvironmentSummary> list_environments(Connection& c);
// The names alone (no counts), at most `limit`, in name order.
std::vector<std::string> environment_names(Connection& c, int limit);
bool delete_environment(Connection& c, const std::string& name);
bool environment_exists(Connection& c, const std::string& name);
// The row id of the environment (a new id for every put): a cache key.
std::optional<std::int64_t> environment_version(Connection& c, const std::string& name);

}  // namespace asr::storage
