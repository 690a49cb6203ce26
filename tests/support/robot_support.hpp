#pragma once
// Real robot-side processes for the tests of the robot adapters: `asr-server sim-robot` on a
// database, and an HTTP proxy between an adapter and a robot that records every exchange (to
// check it against api_spec/robot-protocol.yaml) and injects faults (garbage, 500, slowness).
#include <sys/types.h>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace asr::server {
class HttpServer;
}

namespace asr::test {

class SimRobotProcess {
 public:
  // `start`: "x,y,theta,pan,tilt"; `port` 0 picks a free one.
  SimRobotProcess(const std::string& db, const std::string& environment, const std::string& start,
                  int seed, double time_scale = 0.0, unsigned short port = 0);
  ~SimRobotProcess();
  SimRobotProcess(const SimRobotProcess&) = delete;
  SimRobotProcess& operator=(const SimRobotProcess&) = delete;

  unsigned short port() const { return port_; }
  std::string url() const;
  void kill_hard();

 private:
  pid_t pid_ = -1;
  unsigned short port_ = 0;
};

enum class RobotFault {
  None,
  Garbage,      // 200 with a body that is not JSON
  ServerError,  // 500 problem
  Slow,         // answers after 3 s
};

struct RobotExchange {
  std::string method, path, request_content_type, request_body;
  std::map<std::string, std::string> request_headers;
  int status = 0;  // 0: the upstream robot did not answer
  std::string content_type, body;
};

class RobotProxy {
 public:
  explicit RobotProxy(unsigned short upstream_port);
  ~RobotProxy();
  RobotProxy(const RobotProxy&) = delete;
  RobotProxy& operator=(const RobotProxy&) = delete;

  unsigned short port() const { return port_; }
  std::string url() const;
  void set_upstream(unsigned short port);
  // From now on, calls whose path starts with `path_prefix` get `fault`.
  void set_fault(RobotFault fault, const std::string& path_prefix = "/");
  std::vector<RobotExchange> exchanges() const;

  struct State;  // shared with the proxy's handler

 private:
  std::shared_ptr<State> state_;
  std::unique_ptr<server::HttpServer> server_;
  std::thread runner_;
  unsigned short port_ = 0;
};

// Violations of api_spec/robot-protocol.yaml by an exchange (its request and its answer).
std::vector<std::string> robot_protocol_violations(const RobotExchange& x);

}  // namespace asr::test
