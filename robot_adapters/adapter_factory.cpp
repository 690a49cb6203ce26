#include "robot_adapters/adapter_factory.hpp"

#include "engine/common/error.hpp"
#include "robot_adapters/external/external_robot.hpp"
#include "robot_adapters/http/http_robot.hpp"
#include "robot_adapters/sim/sim_robot.hpp"

namespace asr::robot_adapters {

namespace {
constexpr std::pair<AdapterKind, const char*> kNames[] = {
    {AdapterKind::Sim, "sim"}, {AdapterKind::Http, "http"}, {AdapterKind::External, "external"}};
}

const char* adapter_kind_name(AdapterKind k) {
  for (const auto& [kind, name] : kNames) {
    if (kind == k) return name;
  }
  return "sim";
}

std::optional<AdapterKind> adapter_kind_from(const std::string& name) {
  for (const auto& [kind, n] : kNames) {
    if (name == n) return kind;
  }
  return std::nullopt;
}

Adapter make_adapter(const AdapterSpec& spec, AdapterContext context) {
  Adapter a;
  switch (spec.kind) {
    case AdapterKind::Sim: {
      if (!spec.start) throw InvalidArgument("/robot/start", "the simulated robot needs a start");
      SimOptions sim;
      if (const auto why = standing_problem(context.cost_grid, sim.occupancy_threshold,
                                            spec.start->x, spec.start->y))
        throw InvalidArgument("/robot/start", "the start " + *why);
      sim.seed = context.seed;
      sim.detector = spec.detector;
      sim.motion = spec.motion;
      a.port = std::make_unique<SimRobot>(std::move(context.world), std::move(context.types), sim,
                                          *spec.start, context.cost_grid);
      a.deterministic = true;
      break;
    }
    case AdapterKind::Http: {
      if (spec.url.empty()) throw InvalidArgument("/robot/url", "the http adapter needs a url");
      HttpRobotOptions o;
      o.url = spec.url;
      o.timeout_s = spec.timeout_s;
      o.retries = spec.retries;
      try {
        a.port = std::make_unique<HttpRobot>(o);
      } catch (const InvalidArgument& e) {
        throw InvalidArgument("/robot/url", e.what());
      }
      break;
    }
    case AdapterKind::External: {
      ExternalRobotOptions o;
      if (spec.capabilities) o.capabilities = *spec.capabilities;
      o.start = spec.start;
      o.timeout_s = spec.timeout_s;
      auto robot = std::make_unique<ExternalRobot>(o);
      a.commands = robot.get();
      a.port = std::move(robot);
      break;
    }
  }
  return a;
}

}  // namespace asr::robot_adapters
