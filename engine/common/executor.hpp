#pragma once
// Where the engine's parallel loops run. The caller owns the threads and lends them: the server
// shares one pool among its requests, tests and sessions run inline. No engine code starts a
// thread of its own.
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace asr {

class Executor {
 public:
  virtual ~Executor() = default;
  // Runs task(0) … task(n − 1), possibly side by side, and returns once all have returned. The
  // first exception a task throws is rethrown here after the others have ended.
  virtual void run(std::size_t n, const std::function<void(std::size_t)>& task) = 0;
  // How many tasks may run at once (1 = inline).
  virtual std::size_t concurrency() const = 0;
};

// Runs the tasks one after the other on the calling thread.
Executor& inline_executor();

// A fixed set of threads; the caller of run() works on its own loop too, so a run from inside a
// task cannot wait for threads that are all busy waiting.
class ThreadPool : public Executor {
 public:
  explicit ThreadPool(std::size_t threads);
  ~ThreadPool() override;
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  void run(std::size_t n, const std::function<void(std::size_t)>& task) override;
  std::size_t concurrency() const override { return workers_.size() + 1; }

 private:
  void work();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace asr
