#pragma once
// The one place that knows the concrete robot adapters: a session names one (`robot.adapter`)
// and gets a RobotPort. Sessions and the server hold only the port (and, for a client-driven
// robot, its command channel).
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/nbv/planner.hpp"
#include "engine/scene/environment.hpp"
#include "engine/scene/object_type.hpp"
#include "engine/search/robot_port.hpp"
#include "robot_adapters/robot_commands.hpp"
#include "robot_adapters/sim/sensing.hpp"

namespace asr::robot_adapters {

enum class AdapterKind {
  Sim,       // the simulated MILD, in-process
  Http,      // a robot-side bridge serving the robot protocol
  External,  // the API client performs the robot's commands
};
const char* adapter_kind_name(AdapterKind k);  // "sim", "http", "external"
std::optional<AdapterKind> adapter_kind_from(const std::string& name);

struct AdapterSpec {
  AdapterKind kind = AdapterKind::Sim;
  std::optional<robot::RobotConfiguration> start;         // sim: required; external: optional
  std::string url;                                        // http
  double timeout_s = 10.0;                                // http: per call; external: per command
  int retries = 2;                                        // http
  std::optional<search::RobotCapabilities> capabilities;  // external: what the robot is
  DetectorModel detector;                                 // sim: how its detection errs
  MotionModel motion;                                     // sim: how its moves err
};

// What the simulator simulates (the environment's placements, metadata, occupancy).
struct AdapterContext {
  std::vector<scene::ObjectPlacement> world;
  std::map<std::string, scene::ObjectTypeInfo> types;
  const scene::CostGrid* cost_grid = nullptr;  // outlives the adapter
  std::uint64_t seed = 1;
};

struct Adapter {
  std::unique_ptr<search::RobotPort> port;
  CommandChannel* commands = nullptr;  // the client-driven robot's commands; else nullptr
  // Same inputs, same answers (the in-process simulator): rebuilt by repeating its steps.
  bool deterministic = false;
};

// Throws InvalidArgument naming the field of `spec` that does not fit the adapter.
Adapter make_adapter(const AdapterSpec& spec, AdapterContext context);

}  // namespace asr::robot_adapters
