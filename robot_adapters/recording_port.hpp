#pragma once
// Recording and replaying a robot's answers. A session on a robot that is not deterministic is
// rebuilt after a restart from the answers its robot gave (its detections are the world model,
// its moves the robot state): the recorded answers are served in order, then the live robot
// takes over, and is first asked where it is.
#include <string>
#include <vector>

#include "engine/search/robot_port.hpp"

namespace asr::robot_adapters {

enum class RobotCallKind { Capabilities, State, Move, Detect, Failure };
const char* robot_call_kind_name(RobotCallKind k);
RobotCallKind robot_call_kind_from(const std::string& name);  // throws InvalidArgument

// One answer, its payload in the robot protocol's JSON.
struct RobotCall {
  RobotCallKind kind = RobotCallKind::State;
  std::string payload;
};

class RecordingPort final : public search::RobotPort {
 public:
  // `recorded`: the answers of an earlier run of the same session, served first.
  RecordingPort(search::RobotPort& live, std::vector<RobotCall> recorded);

  search::RobotCapabilities capabilities() override;
  search::RobotState state() override;
  search::MoveResult move_to(const robot::RobotConfiguration& goal) override;
  search::DetectionResult detect(const std::vector<std::string>& types) override;
  void stop() override { live_.stop(); }

  bool replaying() const { return next_ < recorded_.size(); }
  // The answers recorded since the last call (to be persisted with the step).
  std::vector<RobotCall> take_new_calls();

 private:
  // The next recorded answer, which must be of `kind` (a failure is thrown as it was given);
  // nullptr once the record is used up.
  const RobotCall* replay(RobotCallKind kind);
  void record(RobotCallKind kind, std::string payload);
  template <class F>
  auto live_call(F&& f) -> decltype(f());

  search::RobotPort& live_;
  std::vector<RobotCall> recorded_;
  std::size_t next_ = 0;
  std::vector<RobotCall> fresh_;
  robot::RobotDescription robot_ = robot::RobotDescription::mild();  // from the capabilities
};

}  // namespace asr::robot_adapters
