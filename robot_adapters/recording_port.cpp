#include "robot_adapters/recording_port.hpp"

#include "engine/common/error.hpp"
#include "robot_adapters/protocol/robot_protocol.hpp"

namespace asr::robot_adapters {

namespace rp = robot_protocol;
using json = nlohmann::json;

namespace {
constexpr std::pair<RobotCallKind, const char*> kNames[] = {
    {RobotCallKind::Capabilities, "capabilities"},
    {RobotCallKind::State, "state"},
    {RobotCallKind::Move, "move"},
    {RobotCallKind::Detect, "detect"},
    {RobotCallKind::Failure, "failure"}};
}  // namespace

const char* robot_call_kind_name(RobotCallKind k) {
  for (const auto& [kind, name] : kNames) {
    if (kind == k) return name;
  }
  return "failure";
}

RobotCallKind robot_call_kind_from(const std::string& name) {
  for (const auto& [kind, n] : kNames) {
    if (name == n) return kind;
  }
  throw InvalidArgument("kind", "unknown robot call kind '" + name + "'");
}

RecordingPort::RecordingPort(search::RobotPort& live, std::vector<RobotCall> recorded)
    : live_(live), recorded_(std::move(recorded)) {}

const RobotCall* RecordingPort::replay(RobotCallKind kind) {
  if (next_ >= recorded_.size()) return nullptr;
  const RobotCall& c = recorded_[next_++];
  if (c.kind == RobotCallKind::Failure) {
    const json f = json::parse(c.payload);
    throw search::RobotError(f.at("failure").get<std::string>() == "robot_unavailable"
                                 ? search::RobotFailure::Unavailable
                                 : search::RobotFailure::Error,
                             f.at("call").get<std::string>(), f.at("message").get<std::string>());
  }
  if (c.kind != kind) {
    throw std::logic_error(std::string("replay diverged: the session asked for ") +
                           robot_call_kind_name(kind) + " where it had asked for " +
                           robot_call_kind_name(c.kind));
  }
  return &c;
}

void RecordingPort::record(RobotCallKind kind, std::string payload) {
  fresh_.push_back({kind, std::move(payload)});
}

template <class F>
auto RecordingPort::live_call(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const search::RobotError& e) {
    record(RobotCallKind::Failure, json{{"failure", search::robot_failure_name(e.failure())},
                                        {"call", e.call()},
                                        {"message", e.message()}}
                                       .dump());
    throw;
  }
}

search::RobotCapabilities RecordingPort::capabilities() {
  search::RobotCapabilities c;
  if (const auto* r = replay(RobotCallKind::Capabilities)) {
    c = rp::read_capabilities(json::parse(r->payload));
  } else {
    c = live_call([&] { return live_.capabilities(); });
    record(RobotCallKind::Capabilities, rp::write_capabilities(c).dump());
  }
  robot_ = c.robot;
  return c;
}

search::RobotState RecordingPort::state() {
  if (const auto* r = replay(RobotCallKind::State)) {
    const auto c = rp::read_state(json::parse(r->payload));
    return {c, robot::view_pose(robot_, c)};
  }
  const auto s = live_call([&] { return live_.state(); });
  record(RobotCallKind::State,
         json{{"configuration", json_fields::write_robot_configuration(s.configuration)}}.dump());
  return s;
}

search::MoveResult RecordingPort::move_to(const robot::RobotConfiguration& goal) {
  if (const auto* r = replay(RobotCallKind::Move))
    return rp::read_move_result(json::parse(r->payload));
  const auto m = live_call([&] { return live_.move_to(goal); });
  record(RobotCallKind::Move, rp::write_move_result(m).dump());
  return m;
}

search::DetectionResult RecordingPort::detect(const std::vector<std::string>& types) {
  if (const auto* r = replay(RobotCallKind::Detect))
    return rp::read_detection_result(json::parse(r->payload));
  const auto d = live_call([&] { return live_.detect(types); });
  record(RobotCallKind::Detect, rp::write_detection_result(d).dump());
  return d;
}

std::vector<RobotCall> RecordingPort::take_new_calls() {
  std::vector<RobotCall> out;
  out.swap(fresh_);
  return out;
}

}  // namespace asr::robot_adapters
