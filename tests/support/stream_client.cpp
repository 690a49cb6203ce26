#include "tests/support/stream_client.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>

namespace asr::test {

StreamClient::StreamClient(unsigned short port, const std::string& target,
                           const std::vector<std::pair<std::string, std::string>>& headers,
                           int receive_buffer) {
  fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd_ < 0) throw std::runtime_error("socket failed");
  if (receive_buffer > 0)
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
    throw std::runtime_error("connect failed");
  std::string req = "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n";
  for (const auto& [k, v] : headers) req += k + ": " + v + "\r\n";
  req += "\r\n";
  if (::send(fd_, req.data(), req.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(req.size()))
    throw std::runtime_error("send failed");
}

StreamClient::~StreamClient() {
  if (fd_ >= 0) ::close(fd_);
}

bool StreamClient::read_some(int timeout_ms) {
  if (closed_) return false;
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, std::max(0, timeout_ms)) <= 0) return false;
  char buf[16384];
  const auto n = ::recv(fd_, buf, sizeof buf, 0);
  if (n <= 0) {
    closed_ = true;
    return false;
  }
  raw_.append(buf, static_cast<std::size_t>(n));
  decode();
  return true;
}

// Splits the head off, then takes every whole chunk from the raw bytes into the body.
void StreamClient::decode() {
  if (head_.empty()) {
    const auto end = raw_.find("\r\n\r\n");
    if (end == std::string::npos) return;
    head_ = raw_.substr(0, end + 2);
    raw_.erase(0, end + 4);
    status_ = std::stoi(head_.substr(9, 3));
  }
  for (;;) {
    const auto line = raw_.find("\r\n");
    if (line == std::string::npos) return;
    const std::size_t size = std::stoul(raw_.substr(0, line), nullptr, 16);
    if (raw_.size() < line + 2 + size + 2) return;
    if (size == 0) {
      complete_ = true;
      raw_.clear();
      return;
    }
    body_ += raw_.substr(line + 2, size);
    raw_.erase(0, line + 2 + size + 2);
  }
}

bool StreamClient::wait_for(const std::string& needle, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (body_.find(needle) == std::string::npos) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0 || closed_) return false;
    read_some(static_cast<int>(left));
  }
  return true;
}

bool StreamClient::wait_closed(int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!closed_) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) return false;
    read_some(static_cast<int>(left));
  }
  return true;
}

std::vector<SseEvent> parse_sse(const std::string& body) {
  std::vector<SseEvent> out;
  std::size_t start = 0;
  while (start < body.size()) {
    auto end = body.find("\n\n", start);
    if (end == std::string::npos) end = body.size();
    SseEvent e;
    bool any = false;
    std::size_t pos = start;
    while (pos < end) {
      auto nl = body.find('\n', pos);
      if (nl == std::string::npos || nl > end) nl = end;
      const std::string line = body.substr(pos, nl - pos);
      if (line.rfind("id: ", 0) == 0) e.id = std::stoi(line.substr(4));
      if (line.rfind("event: ", 0) == 0) e.event = line.substr(7), any = true;
      if (line.rfind("data: ", 0) == 0) e.data = line.substr(6), any = true;
      pos = nl + 1;
    }
    if (any) out.push_back(std::move(e));
    start = end + 2;
  }
  return out;
}

}  // namespace asr::test
