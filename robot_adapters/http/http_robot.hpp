#pragma once
// A robot served over the robot protocol (api_spec/robot-protocol.yaml) by a robot-side
// bridge: `asr-server sim-robot`, the ROS 1 bridge, or a robot's own service. Every call has a
// deadline; calls that do not change the robot (capabilities, state) and moves and detections
// carrying an idempotency key are retried with backoff when no answer came. A move answered
// with 202 is polled until it ends. Failures are RobotErrors naming the call.
#include <atomic>
#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "engine/search/robot_port.hpp"
#include "robot_adapters/http/http_transport.hpp"

namespace asr::robot_adapters {

struct HttpRobotOptions {
  std::string url;              // http://host:port[/base]
  double timeout_s = 10.0;      // per call
  int retries = 2;              // further attempts after a call without answer
  double backoff_s = 0.2;       // before the first retry; doubled for each next one
  double move_timeout_s = 600;  // a move answered with 202: how long to poll for its end
};

class HttpRobot final : public search::RobotPort {
 public:
  explicit HttpRobot(HttpRobotOptions options);  // throws InvalidArgument for a bad url

  search::RobotCapabilities capabilities() override;
  search::RobotState state() override;  // asks the robot once, then follows its moves
  search::MoveResult move_to(const robot::RobotConfiguration& goal) override;
  search::DetectionResult detect(const std::vector<std::string>& types) override;
  void stop() override;

 private:
  // The exchange with retries; throws RobotError(Unavailable) when no attempt got an answer.
  HttpAnswer call(const std::string& call_name, const HttpExchange& x);
  // The JSON of a 2xx answer; RobotError(Error) for another status or a body that is not JSON.
  nlohmann::json json_of(const std::string& call_name, const HttpAnswer& a);
  search::MoveResult await_operation(const std::string& location);
  std::string next_key();

  HttpRobotOptions options_;
  HttpUrl url_;
  std::optional<search::RobotCapabilities> capabilities_;
  std::optional<robot::RobotConfiguration> current_;
  std::string key_prefix_;
  std::uint64_t key_counter_ = 0;
  std::atomic<bool> stopping_{false};
};

}  // namespace asr::robot_adapters
