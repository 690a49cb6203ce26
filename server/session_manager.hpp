#pragma once
// ASR sessions of the server: built from their creation request, stepped on request or run to
// the end on a background thread, written to SQLite after every step, and rebuilt after a
// restart by replaying the recorded number of steps (the simulated robot is deterministic).
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "engine/search/asr_session.hpp"
#include "robot_adapters/sim/sim_robot.hpp"
#include "server/json_io.hpp"
#include "server/recognizer_cache.hpp"
#include "storage/database.hpp"

namespace asr::server {

class App;

struct LiveSession {
  std::mutex mutex;  // guards everything below while stepping
  std::string id;
  json request;
  std::vector<std::shared_ptr<const CompiledModel>> models;
  std::vector<std::unique_ptr<scene::Demonstration>> demonstrations;
  std::vector<scene::ObjectPlacement> world;
  std::unique_ptr<nbv::CostGrid> grid;
  std::unique_ptr<robot_adapters::SimRobot> robot;
  std::unique_ptr<search::AsrSession> session;
  std::size_t persisted_events = 0;
  std::atomic<bool> running{false};
  std::atomic<bool> stop{false};
};

class SessionManager {
 public:
  explicit SessionManager(App& app) : app_(app) {}
  ~SessionManager();  // stops and joins running sessions (their steps are persisted)
  SessionManager(const SessionManager&) = delete;
  SessionManager& operator=(const SessionManager&) = delete;

  // Validates and creates; returns the summary. Throws InvalidArgument/NotFound/Conflict.
  json create(const json& request);
  json summary(const std::string& id);
  json list();
  json step(const std::string& id);  // 409 when finished
  json run(const std::string& id);   // starts the background run; 409 when finished
  json cancel(const std::string& id);
  void remove(const std::string& id);
  // Events after `after`, up to `limit`; waits up to `wait_ms` for one if there is none yet
  // and the session is still going.
  json events(const std::string& id, int after, int limit, int wait_ms, bool* finished);

 private:
  std::shared_ptr<LiveSession> load(const std::string& id);
  std::shared_ptr<LiveSession> build(const std::string& id, const json& request);
  void persist(LiveSession& s);
  json summary_of(LiveSession& s);
  bool step_once(LiveSession& s);

  App& app_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<LiveSession>> live_;
  std::vector<std::thread> runners_;
  std::atomic<std::uint64_t> counter_{0};
};

}  // namespace asr::server
