#pragma once
// The threads that run sessions: a fixed number of workers and a queue of jobs. A running
// session is one job per step, queued again after each step, so that sessions share the workers
// in turn and a finished session holds nothing.
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <stop_token>
#include <thread>
#include <vector>

namespace asr::server {

class SessionExecutor {
 public:
  using Job = std::function<void(std::stop_token)>;

  explicit SessionExecutor(int threads);
  ~SessionExecutor();  // asks the jobs to stop, drops the queued ones, joins
  SessionExecutor(const SessionExecutor&) = delete;
  SessionExecutor& operator=(const SessionExecutor&) = delete;

  void submit(Job job);
  int threads() const { return static_cast<int>(workers_.size()); }

 private:
  void work(std::stop_token stop);

  std::mutex mutex_;
  std::condition_variable_any cv_;
  std::deque<Job> queue_;
  std::vector<std::jthread> workers_;
};

}  // namespace asr::server
