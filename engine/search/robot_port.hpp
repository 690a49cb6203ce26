#pragma once
// The robot port the ASR state machine drives (ARCHITECTURE.md "Robot adapters"). The engine
// declares it; robot_adapters/ implements it (the simulated MILD, the HTTP bridge), so the
// engine never depends on an adapter.
#include <string>
#include <vector>

#include "engine/geometry/pose.hpp"
#include "engine/robot/robot_model.hpp"

namespace asr::search {

struct RobotState {
  robot::RobotConfiguration configuration;
  geometry::Pose view;  // the view frame of the current configuration
};

struct MoveResult {
  bool reached = false;  // false: the robot could not get there (it may have moved partway)
  robot::RobotConfiguration configuration;  // where it is now
  double seconds = 0.0;                     // robot time spent
  std::string error;                        // why it was not reached
};

struct Detection {
  std::string type;
  std::string instance_id;
  geometry::Pose pose;  // world frame
  double confidence = 1.0;
};

struct DetectionResult {
  std::vector<Detection> objects;
  double seconds = 0.0;  // robot time spent
};

// One robot per session. Implementations are not required to be thread-safe: a session calls
// them from one thread at a time.
class RobotPort {
 public:
  virtual ~RobotPort() = default;
  RobotPort() = default;
  RobotPort(const RobotPort&) = delete;
  RobotPort& operator=(const RobotPort&) = delete;

  virtual RobotState state() = 0;
  virtual MoveResult move_to(const robot::RobotConfiguration& goal) = 0;
  virtual DetectionResult detect(const std::vector<std::string>& types) = 0;
};

}  // namespace asr::search
