#pragma once
// What the simulated robot simulates, read from the database: an environment's object
// placements, the object types' metadata and the environment's occupancy as a cost grid.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/nbv/planner.hpp"
#include "engine/scene/environment.hpp"
#include "engine/scene/object_type.hpp"
#include "storage/connection.hpp"

namespace asr::server {

struct SimWorld {
  std::vector<scene::ObjectPlacement> objects;
  std::map<std::string, scene::ObjectTypeInfo> types;
  std::unique_ptr<scene::CostGrid> grid;  // null without an occupancy map
};

// `environment` as the request names it at `pointer`: one the database lacks is an
// InvalidArgument there with the closest names (require_environment_reference).
SimWorld load_sim_world(storage::Connection& c, const std::string& environment,
                        const nbv::NbvParameters& nbv, const std::string& pointer);

}  // namespace asr::server
