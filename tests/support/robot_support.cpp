#include "tests/support/robot_support.hpp"

#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <thread>

#include "robot_adapters/http/http_transport.hpp"
#include "server/http/http_server.hpp"
#include "tests/contract/openapi_validator.hpp"
#include "tests/support/test_server.hpp"

namespace asr::test {

SimRobotProcess::SimRobotProcess(const std::string& db, const std::string& environment,
                                 const std::string& start, int seed, double time_scale,
                                 unsigned short port) {
  port_ = spawn_asr_server({"sim-robot", "--db", db, "--environment", environment, "--port",
                            std::to_string(port), "--start", start, "--seed", std::to_string(seed),
                            "--time-scale", std::to_string(time_scale)},
                           &pid_);
}

SimRobotProcess::~SimRobotProcess() {
  kill_hard();
}

std::string SimRobotProcess::url() const {
  return "http://127.0.0.1:" + std::to_string(port_);
}

void SimRobotProcess::kill_hard() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

struct RobotProxy::State {
  mutable std::mutex mutex;
  unsigned short upstream = 0;
  RobotFault fault = RobotFault::None;
  std::string fault_prefix = "/";
  std::vector<RobotExchange> exchanges;
};

namespace {

server::HttpResponse forward(RobotProxy::State& st, const server::HttpRequest& req);

}  // namespace

RobotProxy::RobotProxy(unsigned short upstream_port) : state_(std::make_shared<State>()) {
  state_->upstream = upstream_port;
  server::HttpServerOptions o;
  o.port = 0;
  o.worker_threads = 4;
  o.shutdown_grace = std::chrono::seconds(1);
  o.body_limit = [](const std::string&, const std::string&) { return std::size_t{1} << 24; };
  o.error_response = [](int status, const std::string& detail) {
    server::HttpResponse r;
    r.status = status;
    r.body = detail;
    return r;
  };
  auto st = state_;
  server_ = std::make_unique<server::HttpServer>(
      o, [st](const server::HttpRequest& r) { return forward(*st, r); });
  port_ = server_->start();
  runner_ = std::thread([this] { server_->run(); });
}

RobotProxy::~RobotProxy() {
  server_->stop();
  runner_.join();
}

std::string RobotProxy::url() const {
  return "http://127.0.0.1:" + std::to_string(port_);
}

void RobotProxy::set_upstream(unsigned short port) {
  std::lock_guard lock(state_->mutex);
  state_->upstream = port;
}

void RobotProxy::set_fault(RobotFault fault, const std::string& path_prefix) {
  std::lock_guard lock(state_->mutex);
  state_->fault = fault;
  state_->fault_prefix = path_prefix;
}

std::vector<RobotExchange> RobotProxy::exchanges() const {
  std::lock_guard lock(state_->mutex);
  return state_->exchanges;
}

namespace {

server::HttpResponse forward(RobotProxy::State& st, const server::HttpRequest& req) {
  RobotFault fault;
  unsigned short upstream;
  {
    std::lock_guard lock(st.mutex);
    fault = req.path.rfind(st.fault_prefix, 0) == 0 ? st.fault : RobotFault::None;
    upstream = st.upstream;
  }
  RobotExchange x{req.method, req.path, req.header("content-type"), req.body, req.headers, 0,
                  "",         ""};
  server::HttpResponse r;
  if (fault == RobotFault::Garbage) {
    r.status = 200;
    r.content_type = "application/json";
    r.body = "<html>not json";
  } else if (fault == RobotFault::ServerError) {
    r.status = 500;
    r.content_type = "application/problem+json";
    r.body =
        R"({"type":"urn:test:fault","title":"Fault","status":500,"detail":"injected failure"})";
  } else {
    if (fault == RobotFault::Slow) std::this_thread::sleep_for(std::chrono::seconds(3));
    try {
      robot_adapters::HttpExchange call{req.method, req.target, req.body, {}};
      if (!req.header("idempotency-key").empty())
        call.headers.emplace_back("Idempotency-Key", req.header("idempotency-key"));
      const auto a = robot_adapters::http_exchange({"127.0.0.1", std::to_string(upstream), ""},
                                                   call, std::chrono::seconds(60));
      r.status = a.status;
      r.content_type = a.content_type;
      r.body = a.body;
      if (!a.location.empty()) r.headers.emplace_back("Location", a.location);
    } catch (const robot_adapters::TransportError&) {
      r.status = 0;  // the robot is gone: so is the answer
      r.close_connection = true;
    }
  }
  x.status = r.status;
  x.content_type = r.content_type;
  x.body = r.body;
  {
    std::lock_guard lock(st.mutex);
    st.exchanges.push_back(x);
  }
  if (r.status == 0) {  // no answer: a 502 the adapter must not mistake for the robot's
    r.status = 502;
    r.content_type = "text/plain";
    r.body = "upstream robot unavailable";
  }
  return r;
}

}  // namespace

std::vector<std::string> robot_protocol_violations(const RobotExchange& x) {
  const auto& v = OpenApiValidator::robot_protocol();
  auto out = v.check_request(x.method, x.path, x.request_content_type, x.request_body);
  if (x.status != 0) {
    for (auto& e : v.check(x.method, x.path, x.status, x.content_type, x.body)) out.push_back(e);
  }
  return out;
}

}  // namespace asr::test
