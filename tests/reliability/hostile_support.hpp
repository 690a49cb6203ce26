#pragma once
// Helpers of the hostile-client suite: many raw connections at once, the descriptor limit, a
// background load of ordinary requests, and the server process's memory.
#include <sys/types.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

namespace asr::test {

// Raises this process's soft descriptor limit towards `wanted` (children inherit it); returns
// the limit now in force.
long raise_fd_limit(long wanted);

// `count` loopback connections to `port`, each sent `request` at once; all closed (by the
// client) when the object dies or close_all() is called. Connections that could not be made
// are counted in failed().
class RawConnections {
 public:
  RawConnections(unsigned short port, int count, const std::string& request);
  ~RawConnections();
  RawConnections(const RawConnections&) = delete;
  RawConnections& operator=(const RawConnections&) = delete;
  void close_all();
  int open() const { return static_cast<int>(fds_.size()); }
  int failed() const { return failed_; }

 private:
  std::vector<int> fds_;
  int failed_ = 0;
};

// Ordinary requests from `threads` threads until stopped: each thread cycles through `targets`
// ("METHOD PATH" or "POST PATH BODY"); counts answers by class.
class BackgroundLoad {
 public:
  BackgroundLoad(unsigned short port, std::vector<std::string> targets, int threads);
  ~BackgroundLoad();
  BackgroundLoad(const BackgroundLoad&) = delete;
  BackgroundLoad& operator=(const BackgroundLoad&) = delete;
  void stop();
  long answered() const { return answered_.load(); }
  long server_errors() const { return server_errors_.load(); }  // 5xx other than 503
  long failures() const { return failures_.load(); }            // no answer at all

 private:
  std::atomic<bool> stop_{false};
  std::atomic<long> answered_{0}, server_errors_{0}, failures_{0};
  std::vector<std::thread> threads_;
};

// VmRSS and VmHWM of a process in KiB (-1 when unknown).
long rss_kib(pid_t pid);
long peak_rss_kib(pid_t pid);
// Open descriptors of a process.
int open_fds(pid_t pid);
// User + system CPU time of a process in seconds.
double cpu_seconds(pid_t pid);
// Whether the process still runs.
bool alive(pid_t pid);

}  // namespace asr::test
