#include "robot_adapters/http/http_robot.hpp"

#include <random>
#include <thread>

#include "engine/common/error.hpp"
#include "robot_adapters/protocol/robot_protocol.hpp"

namespace asr::robot_adapters {

namespace rp = robot_protocol;
using json = nlohmann::json;
using search::RobotError;
using search::RobotFailure;

namespace {

std::chrono::milliseconds millis(double seconds) {
  return std::chrono::milliseconds(static_cast<long long>(seconds * 1000.0));
}

std::string random_prefix() {
  std::random_device rd;  // keys only need to be unique, not reproducible
  const std::uint64_t v = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (int i = 0; i < 12; ++i) s += hex[(v >> (4 * i)) & 15];
  return s;
}

// The `detail` (or `title`) of a problem answer, else the start of the body.
std::string problem_text(const HttpAnswer& a) {
  try {
    const json p = json::parse(a.body);
    if (p.is_object()) {
      if (p.contains("detail") && p["detail"].is_string()) return p["detail"].get<std::string>();
      if (p.contains("title") && p["title"].is_string()) return p["title"].get<std::string>();
    }
  } catch (const json::exception&) {
  }
  return a.body.substr(0, 200);
}

}  // namespace

HttpRobot::HttpRobot(HttpRobotOptions options)
    : options_(std::move(options)),
      url_(HttpUrl::parse(options_.url)),
      key_prefix_(random_prefix()) {}

std::string HttpRobot::next_key() {
  return key_prefix_ + "-" + std::to_string(++key_counter_);
}

HttpAnswer HttpRobot::call(const std::string& call_name, const HttpExchange& x) {
  double backoff = options_.backoff_s;
  std::string last;
  for (int attempt = 0; attempt <= options_.retries; ++attempt) {
    if (attempt > 0) {
      std::this_thread::sleep_for(millis(backoff));
      backoff *= 2;
    }
    if (stopping_) throw RobotError(RobotFailure::Unavailable, call_name, "stopped");
    try {
      return http_exchange(url_, x, millis(options_.timeout_s));
    } catch (const TransportError& e) {
      last = e.what();
    }
  }
  throw RobotError(RobotFailure::Unavailable, call_name,
                   last + " (" + std::to_string(options_.retries + 1) + " attempts)");
}

json HttpRobot::json_of(const std::string& call_name, const HttpAnswer& a) {
  if (a.status < 200 || a.status > 299)
    throw RobotError(RobotFailure::Error, call_name,
                     "HTTP " + std::to_string(a.status) + ": " + problem_text(a));
  try {
    return json::parse(a.body);
  } catch (const json::exception& e) {
    throw RobotError(RobotFailure::Error, call_name,
                     "the answer is not JSON: " + std::string(e.what()));
  }
}

// Reads a protocol body; a body that does not follow the protocol is a robot error.
template <class F>
auto read_or_fail(const std::string& call_name, F&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const InvalidArgument& e) {
    throw RobotError(
        RobotFailure::Error, call_name,
        "the answer does not follow the robot protocol: " + e.pointer() + ": " + e.what());
  } catch (const json::exception& e) {
    throw RobotError(RobotFailure::Error, call_name,
                     "the answer does not follow the robot protocol: " + std::string(e.what()));
  }
}

search::RobotCapabilities HttpRobot::capabilities() {
  if (!capabilities_) {
    const std::string name = "GET /capabilities";
    const json body = json_of(name, call(name, {"GET", "/capabilities", "", {}}));
    capabilities_ = read_or_fail(name, [&] { return rp::read_capabilities(body); });
  }
  return *capabilities_;
}

search::RobotState HttpRobot::state() {
  const auto robot = capabilities().robot;
  if (!current_) {
    const std::string name = "GET /state";
    const json body = json_of(name, call(name, {"GET", "/state", "", {}}));
    current_ = read_or_fail(name, [&] { return rp::read_state(body); });
  }
  return {*current_, robot::view_pose(robot, *current_)};
}

search::MoveResult HttpRobot::move_to(const robot::RobotConfiguration& goal) {
  const std::string name = "POST /move";
  current_.reset();  // unknown until the answer says where the robot is
  const HttpAnswer a = call(
      name,
      {"POST", "/move", rp::write_move_request(goal).dump(), {{"Idempotency-Key", next_key()}}});
  search::MoveResult m;
  if (a.status == 202) {
    m = await_operation(a.location.empty() ? std::string() : a.location);
  } else if (a.status == 422) {  // the goal is unreachable: a result, not a failure
    m = read_or_fail(name, [&] { return rp::read_move_result(json::parse(a.body)); });
    m.reached = false;
  } else {
    const json body = json_of(name, a);
    m = read_or_fail(name, [&] { return rp::read_move_result(body); });
  }
  current_ = m.configuration;
  return m;
}

search::MoveResult HttpRobot::await_operation(const std::string& location) {
  const std::string name = "GET " + (location.empty() ? std::string("/operations") : location);
  if (location.empty())
    throw RobotError(RobotFailure::Error, "POST /move", "a 202 answer without a Location header");
  std::string target = location;  // absolute path on the bridge, relative to its base
  if (!url_.base.empty() && target.rfind(url_.base, 0) == 0)
    target = target.substr(url_.base.size());
  const auto deadline = std::chrono::steady_clock::now() + millis(options_.move_timeout_s);
  for (;;) {
    const json op = json_of(name, call(name, {"GET", target, "", {}}));
    const std::string status =
        read_or_fail(name, [&] { return op.at("status").get<std::string>(); });
    if (status == "succeeded")
      return read_or_fail(name, [&] { return rp::read_move_result(op.at("result"), "/result"); });
    if (status == "failed") {
      const json& p = op.contains("problem") ? op["problem"] : op;
      if (p.value("type", "") == rp::kUnreachable) {
        auto m = read_or_fail(name, [&] { return rp::read_move_result(p, "/problem"); });
        m.reached = false;
        return m;
      }
      throw RobotError(RobotFailure::Error, "POST /move", p.value("detail", "the move failed"));
    }
    if (status != "running")
      throw RobotError(RobotFailure::Error, name, "unknown operation status '" + status + "'");
    if (stopping_) throw RobotError(RobotFailure::Unavailable, name, "stopped");
    if (std::chrono::steady_clock::now() > deadline)
      throw RobotError(
          RobotFailure::Unavailable, name,
          "the move did not end within " + std::to_string(options_.move_timeout_s) + " s");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

search::DetectionResult HttpRobot::detect(const std::vector<std::string>& types) {
  const std::string name = "POST /detect";
  const json body = json_of(name, call(name, {"POST",
                                              "/detect",
                                              rp::write_detect_request(types).dump(),
                                              {{"Idempotency-Key", next_key()}}}));
  return read_or_fail(name, [&] { return rp::read_detection_result(body); });
}

void HttpRobot::stop() {
  stopping_ = true;
  try {  // best effort: the robot stops; a call in progress ends at its deadline or next poll
    http_exchange(url_, {"POST", "/stop", "", {}}, millis(std::min(options_.timeout_s, 2.0)));
  } catch (const TransportError&) {
  }
}

}  // namespace asr::robot_adapters
