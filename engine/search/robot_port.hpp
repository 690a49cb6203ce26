#pragma once
// The robot port the ASR state machine drives (ARCHITECTURE.md "Robot adapters"). The engine
// declares it; robot_adapters/ implements it (the simulated MILD, a robot over HTTP, a robot
// driven by the client), so the engine never depends on an adapter.
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/geometry/pose.hpp"
#include "engine/nbv/planner.hpp"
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

// What a robot declares about itself. Sessions plan with its kinematics and frustum instead of
// MILD's defaults.
struct RobotCapabilities {
  std::string name;
  robot::RobotDescription robot = robot::RobotDescription::mild();  // PTU limits, camera offsets
  geometry::Frustum frustum;
  double base_speed_m_s = 0.35;
  double base_rot_speed_rad_s = 1.0;
  double ptu_speed_rad_s = 1.0;
  std::vector<std::string> detectable_types;  // empty: any type
  // Same inputs, same answers (the simulator for a seed): a session is then rebuilt after a
  // restart by repeating its steps against a fresh robot. Other robots are rebuilt from the
  // answers they gave, recorded with the session.
  bool deterministic = false;
  // Its detections are the truth (a simulator without sensing errors): a session's found objects
  // need no confirmation (WorldModelParameters::confirmations).
  bool exact_detector = false;
};

// Why a robot call failed. A session suspends on either (outcome aborted, resumable by run).
enum class RobotFailure {
  Unavailable,  // no answer: connection refused or lost, timeout
  Error,        // an answer that is an error or not the protocol
};
const char* robot_failure_name(RobotFailure f);  // "robot_unavailable", "robot_error"

class RobotError : public std::runtime_error {
 public:
  RobotError(RobotFailure failure, std::string call, const std::string& message)
      : std::runtime_error(call + ": " + message),
        failure_(failure),
        call_(std::move(call)),
        message_(message) {}
  RobotFailure failure() const { return failure_; }
  const std::string& call() const { return call_; }        // e.g. "POST /move"
  const std::string& message() const { return message_; }  // what the robot or transport said

 private:
  RobotFailure failure_;
  std::string call_;
  std::string message_;
};

// One robot per session. Implementations are not required to be thread-safe: a session calls
// them from one thread at a time, except stop(), which any thread may call. Calls that cannot
// reach the robot throw RobotError.
class RobotPort {
 public:
  virtual ~RobotPort() = default;
  RobotPort() = default;
  RobotPort(const RobotPort&) = delete;
  RobotPort& operator=(const RobotPort&) = delete;

  virtual RobotCapabilities capabilities() = 0;
  virtual RobotState state() = 0;
  virtual MoveResult move_to(const robot::RobotConfiguration& goal) = 0;
  virtual DetectionResult detect(const std::vector<std::string>& types) = 0;
  // Stops the robot and makes a call in progress return soon (thread-safe; default: nothing).
  virtual void stop() {}
};

}  // namespace asr::search
