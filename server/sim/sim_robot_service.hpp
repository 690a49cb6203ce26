#pragma once
// `asr-server sim-robot`: the simulated MILD served over the robot protocol
// (api_spec/robot-protocol.yaml), so that sessions with `adapter: http` — and bridges under
// test — can drive it as they would a real robot. Moves and detections take
// `time_scale` × their simulated seconds of real time; a move longer than `async_after_s`
// answers 202 with an operation to poll. Answers to an Idempotency-Key are stored and repeated.
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "robot_adapters/sim/sim_robot.hpp"
#include "server/http/router.hpp"
#include "storage/database.hpp"

namespace asr::server {

struct SimRobotServiceOptions {
  std::string environment;
  robot::RobotConfiguration start;
  std::uint64_t seed = 1;
  double time_scale = 0.0;     // 0: answer at once
  double async_after_s = 1.0;  // real seconds
  robot_adapters::DetectorModel detector;
  robot_adapters::MotionModel motion;
};

class SimRobotService {
 public:
  SimRobotService(storage::Database& db, SimRobotServiceOptions options);
  ~SimRobotService();
  SimRobotService(const SimRobotService&) = delete;
  SimRobotService& operator=(const SimRobotService&) = delete;

  HttpResponse handle(const HttpRequest& req) { return dispatch(router_, req); }

 private:
  struct Operation {
    bool done = false;
    HttpResponse result;
  };
  HttpResponse move(const HttpRequest& req);
  HttpResponse detect(const HttpRequest& req);
  HttpResponse operation(const std::string& id);
  // POST /reset {"start"?, "seed"?}: the robot back at a start (--start by default) with its
  // randomness seeded afresh (--seed by default), as the process began; stored answers dropped.
  HttpResponse reset(const HttpRequest& req);
  std::unique_ptr<robot_adapters::SimRobot> make_robot(const robot::RobotConfiguration& start,
                                                       std::uint64_t seed,
                                                       const std::string& pointer) const;
  // The stored answer of a repeated Idempotency-Key, else runs `f` and stores its answer.
  template <class F>
  HttpResponse idempotent(const HttpRequest& req, F&& f);
  void sleep_scaled(double simulated_seconds) const;

  SimRobotServiceOptions options_;
  std::unique_ptr<scene::CostGrid> grid_;
  std::vector<scene::ObjectPlacement> objects_;
  std::map<std::string, scene::ObjectTypeInfo> types_;
  std::unique_ptr<robot_adapters::SimRobot> robot_;
  Router router_;
  std::mutex mutex_;  // the robot is one: one command at a time
  std::mutex state_mutex_;
  std::map<std::string, HttpResponse> answers_;  // by Idempotency-Key
  std::vector<std::string> answer_order_;
  std::map<std::string, std::shared_ptr<Operation>> operations_;
  std::vector<std::jthread> movers_;
  int operation_counter_ = 0;
};

}  // namespace asr::server
