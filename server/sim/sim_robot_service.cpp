#include "server/sim/sim_robot_service.hpp"

#include <chrono>
#include <ctime>

#include "engine/common/error.hpp"
#include "robot_adapters/protocol/robot_protocol.hpp"
#include "server/http/json_io.hpp"
#include "server/http/problem.hpp"
#include "server/service/sim_world.hpp"

namespace asr::server {

namespace rp = robot_protocol;

namespace {

constexpr std::size_t kStoredAnswers = 1000;

std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// The 422 problem of an unreachable goal, carrying the move result's fields.
HttpResponse unreachable(const search::MoveResult& m) {
  json p = rp::write_move_result(m);
  p["type"] = rp::kUnreachable;
  p["title"] = "Goal unreachable";
  p["status"] = 422;
  p["detail"] = m.error.empty() ? "the goal cannot be reached" : m.error;
  HttpResponse r;
  r.status = 422;
  r.content_type = "application/problem+json";
  r.body = p.dump() + "\n";
  return r;
}

}  // namespace

SimRobotService::SimRobotService(storage::Database& db, SimRobotServiceOptions options)
    : options_(std::move(options)) {
  SimWorld world;
  {
    auto c = db.acquire();
    world = load_sim_world(*c, options_.environment, nbv::NbvParameters{}, "--environment");
  }
  if (world.objects.empty())
    throw InvalidArgument("--environment", "environment '" + options_.environment +
                                               "' has no object placements to simulate");
  grid_ = std::move(world.grid);
  objects_ = std::move(world.objects);
  types_ = std::move(world.types);
  robot_ = make_robot(options_.start, options_.seed, "--start");
  router_.add("GET", "/capabilities", [this](const HttpRequest&, const PathParams&) {
    std::lock_guard lock(mutex_);
    return json_response(200, rp::write_capabilities(robot_->capabilities()));
  });
  router_.add("GET", "/state", [this](const HttpRequest&, const PathParams&) {
    std::lock_guard lock(mutex_);
    return json_response(200,
                         rp::write_state(robot_->state(), robot_->capabilities().robot, utc_now()));
  });
  router_.add("POST", "/move", [this](const HttpRequest& r, const PathParams&) { return move(r); });
  router_.add("POST", "/detect",
              [this](const HttpRequest& r, const PathParams&) { return detect(r); });
  router_.add("POST", "/stop", [this](const HttpRequest&, const PathParams&) {
    std::lock_guard lock(mutex_);  // the simulator is never between two configurations
    return json_response(
        200,
        {{"stopped", true},
         {"configuration", json_fields::write_robot_configuration(robot_->state().configuration)}});
  });
  router_.add("POST", "/reset",
              [this](const HttpRequest& r, const PathParams&) { return reset(r); });
  router_.add("GET", "/operations/{id}",
              [this](const HttpRequest&, const PathParams& p) { return operation(p.at("id")); });
}

SimRobotService::~SimRobotService() {
  movers_.clear();
}

void SimRobotService::sleep_scaled(double simulated_seconds) const {
  if (options_.time_scale > 0)
    std::this_thread::sleep_for(
        std::chrono::duration<double>(simulated_seconds * options_.time_scale));
}

template <class F>
HttpResponse SimRobotService::idempotent(const HttpRequest& req, F&& f) {
  const std::string key = req.header("idempotency-key");
  if (!key.empty()) {
    std::lock_guard lock(state_mutex_);
    if (auto it = answers_.find(key); it != answers_.end()) return it->second;
  }
  HttpResponse r = f();
  if (!key.empty() && r.status < 500) {
    std::lock_guard lock(state_mutex_);
    answers_[key] = r;
    answer_order_.push_back(key);
    if (answer_order_.size() > kStoredAnswers) {
      answers_.erase(answer_order_.front());
      answer_order_.erase(answer_order_.begin());
    }
  }
  return r;
}

HttpResponse SimRobotService::move(const HttpRequest& req) {
  const auto goal = rp::read_move_request(parse_json_body(req));
  return idempotent(req, [&] {
    search::MoveResult m;
    {
      std::lock_guard lock(mutex_);
      m = robot_->move_to(goal);
    }
    HttpResponse done = m.reached ? json_response(200, rp::write_move_result(m)) : unreachable(m);
    const double real_s = m.seconds * options_.time_scale;
    if (real_s <= options_.async_after_s) {
      sleep_scaled(m.seconds);
      return done;
    }
    auto op = std::make_shared<Operation>();
    std::string id;
    {
      std::lock_guard lock(state_mutex_);
      id = "op-" + std::to_string(++operation_counter_);
      operations_[id] = op;
      movers_.emplace_back([this, op, done, real_s](std::stop_token stop) {
        const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(real_s);
        while (!stop.stop_requested() && std::chrono::steady_clock::now() < end)
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        std::lock_guard l(state_mutex_);
        op->result = done;
        op->done = true;
      });
    }
    HttpResponse r = json_response(202, {{"id", id}, {"status", "running"}});
    r.headers.emplace_back("Location", "/operations/" + id);
    return r;
  });
}

HttpResponse SimRobotService::operation(const std::string& id) {
  std::lock_guard lock(state_mutex_);
  auto it = operations_.find(id);
  if (it == operations_.end()) throw NotFound("operation", id);
  const Operation& op = *it->second;
  if (!op.done) return json_response(200, {{"id", id}, {"status", "running"}});
  const json body = json::parse(op.result.body);
  if (op.result.status == 200)
    return json_response(200, {{"id", id}, {"status", "succeeded"}, {"result", body}});
  return json_response(200, {{"id", id}, {"status", "failed"}, {"problem", body}});
}

std::unique_ptr<robot_adapters::SimRobot> SimRobotService::make_robot(
    const robot::RobotConfiguration& start, std::uint64_t seed, const std::string& pointer) const {
  robot_adapters::SimOptions sim;
  if (const auto why =
          robot_adapters::standing_problem(grid_.get(), sim.occupancy_threshold, start.x, start.y))
    throw InvalidArgument(pointer, "the start " + *why);
  sim.seed = seed;
  sim.detector = options_.detector;
  sim.motion = options_.motion;
  return std::make_unique<robot_adapters::SimRobot>(objects_, types_, sim, start, grid_.get());
}

HttpResponse SimRobotService::reset(const HttpRequest& req) {
  const json body = req.body.empty() ? json::object() : parse_json_body(req);
  if (!body.is_object()) throw InvalidArgument("", "must be an object");
  for (const auto& [key, value] : body.items()) {
    if (key != "start" && key != "seed") throw InvalidArgument("/" + key, "unknown field");
  }
  const auto start = body.contains("start")
                         ? json_fields::read_robot_configuration(body["start"], "/start")
                         : options_.start;
  std::uint64_t seed = options_.seed;
  if (body.contains("seed")) {
    const json& s = body["seed"];
    if (!s.is_number_unsigned() || s.get<std::uint64_t>() > (1ull << 53))
      throw InvalidArgument("/seed", "must be an integer in 0…2^53");
    seed = s.get<std::uint64_t>();
  }
  auto fresh = make_robot(start, seed, "/start");
  std::lock_guard lock(mutex_);  // not between two configurations: no move is inside the robot
  robot_ = std::move(fresh);
  {
    std::lock_guard answers(state_mutex_);
    answers_.clear();  // answers of the last run are not this run's
    answer_order_.clear();
  }
  return json_response(
      200,
      {{"reset", true},
       {"seed", seed},
       {"configuration", json_fields::write_robot_configuration(robot_->state().configuration)}});
}

HttpResponse SimRobotService::detect(const HttpRequest& req) {
  const auto types = rp::read_detect_request(parse_json_body(req));
  return idempotent(req, [&] {
    search::DetectionResult d;
    {
      std::lock_guard lock(mutex_);
      d = robot_->detect(types);
    }
    sleep_scaled(d.seconds);
    return json_response(200, rp::write_detection_result(d));
  });
}

}  // namespace asr::server
