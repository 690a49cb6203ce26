#include "server/service/session_executor.hpp"

namespace asr::server {

SessionExecutor::SessionExecutor(int threads) {
  for (int i = 0; i < std::max(1, threads); ++i)
    workers_.emplace_back([this](std::stop_token stop) { work(stop); });
}

SessionExecutor::~SessionExecutor() {
  for (auto& w : workers_) w.request_stop();
  cv_.notify_all();
  workers_.clear();  // joins
}

void SessionExecutor::submit(Job job) {
  {
    std::lock_guard lock(mutex_);
    queue_.push_back(std::move(job));
  }
  cv_.notify_one();
}

void SessionExecutor::work(std::stop_token stop) {
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      if (!cv_.wait(lock, stop, [&] { return !queue_.empty(); })) return;  // stop requested
      job = std::move(queue_.front());
      queue_.pop_front();
    }
    job(stop);
  }
}

}  // namespace asr::server
