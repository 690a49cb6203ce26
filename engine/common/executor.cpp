#include "engine/common/executor.hpp"

#include <atomic>
#include <exception>
#include <memory>

namespace asr {

namespace {
class InlineExecutor : public Executor {
 public:
  void run(std::size_t n, const std::function<void(std::size_t)>& task) override {
    for (std::size_t i = 0; i < n; ++i) task(i);
  }
  std::size_t concurrency() const override { return 1; }
};

// One run(): its tasks are claimed by index by whoever takes part (the caller and the pool's
// threads); the caller waits until every claimed task has finished.
struct Loop {
  explicit Loop(std::size_t n, const std::function<void(std::size_t)>& t) : count(n), task(t) {}
  const std::size_t count;
  const std::function<void(std::size_t)>& task;
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::condition_variable done_cv;
  std::size_t done = 0;
  std::exception_ptr error;

  // Claims and runs tasks until none are left.
  void take_part() {
    for (std::size_t i; (i = next.fetch_add(1)) < count;) {
      std::exception_ptr failed;
      try {
        task(i);
      } catch (...) {
        failed = std::current_exception();
      }
      std::lock_guard lock(mutex);
      if (failed && !error) error = failed;
      if (++done == count) done_cv.notify_all();
    }
  }
};
}  // namespace

Executor& inline_executor() {
  static InlineExecutor executor;
  return executor;
}

ThreadPool::ThreadPool(std::size_t threads) {
  for (std::size_t i = 1; i < std::max<std::size_t>(1, threads); ++i)
    workers_.emplace_back([this] { work(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::work() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job();
  }
}

void ThreadPool::run(std::size_t n, const std::function<void(std::size_t)>& task) {
  if (n == 0) return;
  auto loop = std::make_shared<Loop>(n, task);
  const std::size_t helpers = std::min(workers_.size(), n - 1);
  {
    std::lock_guard lock(mutex_);
    for (std::size_t h = 0; h < helpers; ++h) jobs_.emplace_back([loop] { loop->take_part(); });
  }
  if (helpers == 1)
    wake_.notify_one();
  else if (helpers > 1)
    wake_.notify_all();
  loop->take_part();
  std::unique_lock lock(loop->mutex);
  loop->done_cv.wait(lock, [&] { return loop->done == loop->count; });
  if (loop->error) std::rethrow_exception(loop->error);
}

}  // namespace asr
