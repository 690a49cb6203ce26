#include "tests/reliability/hostile_support.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/support/http_client.hpp"

namespace asr::test {

long raise_fd_limit(long wanted) {
  rlimit r{};
  if (::getrlimit(RLIMIT_NOFILE, &r) != 0) return 1024;
  const rlim_t target = std::min<rlim_t>(r.rlim_max, static_cast<rlim_t>(wanted));
  if (r.rlim_cur < target) {
    r.rlim_cur = target;
    ::setrlimit(RLIMIT_NOFILE, &r);
    ::getrlimit(RLIMIT_NOFILE, &r);
  }
  return static_cast<long>(r.rlim_cur);
}

RawConnections::RawConnections(unsigned short port, int count, const std::string& request) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  for (int i = 0; i < count; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0 || ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      if (fd >= 0) ::close(fd);
      ++failed_;
      continue;
    }
    if (!request.empty()) {
      const auto n = ::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
      if (n != static_cast<ssize_t>(request.size())) ++failed_;
    }
    fds_.push_back(fd);
  }
}

RawConnections::~RawConnections() {
  close_all();
}

void RawConnections::close_all() {
  for (int fd : fds_) ::close(fd);
  fds_.clear();
}

BackgroundLoad::BackgroundLoad(unsigned short port, std::vector<std::string> targets, int threads) {
  for (int t = 0; t < threads; ++t) {
    threads_.emplace_back([this, port, targets, t] {
      for (std::size_t i = static_cast<std::size_t>(t); !stop_; ++i) {
        std::istringstream line(targets[i % targets.size()]);
        std::string method, path, body;
        line >> method >> path;
        std::getline(line, body);
        try {
          const auto r = body.empty()
                             ? http_request(port, method, path)
                             : http_request(port, method, path, body.substr(1), "application/json");
          ++answered_;
          if (r.status >= 500 && r.status != 503) ++server_errors_;
        } catch (const std::exception&) {
          ++failures_;
        }
      }
    });
  }
}

BackgroundLoad::~BackgroundLoad() {
  stop();
}

void BackgroundLoad::stop() {
  stop_ = true;
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
}

namespace {
long status_field(pid_t pid, const std::string& name) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(name + ":", 0) == 0) return std::stol(line.substr(name.size() + 1));
  }
  return -1;
}
}  // namespace

long rss_kib(pid_t pid) {
  return status_field(pid, "VmRSS");
}

long peak_rss_kib(pid_t pid) {
  return status_field(pid, "VmHWM");
}

int open_fds(pid_t pid) {
  std::error_code ec;
  int n = 0;
  for (auto it = std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec))
    ++n;
  return n;
}

double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  std::getline(in, stat);
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));
  std::vector<std::string> f;
  for (std::string x; rest >> x;) f.push_back(x);
  if (f.size() < 13) return -1;
  return (std::stod(f[11]) + std::stod(f[12])) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

bool alive(pid_t pid) {
  if (pid <= 0 || ::kill(pid, 0) != 0) return false;
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  std::getline(in, stat);
  const auto paren = stat.rfind(')');
  return paren != std::string::npos && paren + 2 < stat.size() && stat[paren + 2] != 'Z';
}

}  // namespace asr::test
