#include "server/service/sim_world.hpp"

#include "engine/common/error.hpp"
#include "server/service/references.hpp"
#include "storage/environment_store.hpp"
#include "storage/object_type_store.hpp"

namespace asr::server {

SimWorld load_sim_world(storage::Connection& c, const std::string& environment,
                        const nbv::NbvParameters& nbv, const std::string& pointer) {
  require_environment_reference(c, environment, pointer);
  auto env = storage::get_environment(c, environment);
  SimWorld w;
  w.objects = env->objects;
  if (env->occupancy) {
    w.grid = std::make_unique<scene::CostGrid>(*env->occupancy, nbv.occupancy_threshold,
                                               nbv.robot_radius_m, nbv.inflation_m);
  }
  for (const auto& t : storage::list_object_types(c)) w.types[t.type] = t;
  return w;
}

}  // namespace asr::server
