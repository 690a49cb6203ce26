#pragma once
// Command-line and environment configuration of asr-server. Flags override ASR_* variables,
// which override the defaults.
#include <string>
#include <vector>

namespace asr::server {

struct ServeConfig {
  std::string db = "./asr.sqlite";  // ASR_DB
  std::string host = "127.0.0.1";   // ASR_HOST
  int port = 8080;                  // ASR_PORT (0 = any free port)
  int io_threads = 2;               // ASR_IO_THREADS
  int worker_threads = 0;           // ASR_WORKERS (0 = number of cores, at least 2)
  int read_timeout_s = 30;          // ASR_READ_TIMEOUT_S
  int shutdown_grace_s = 20;        // ASR_SHUTDOWN_GRACE_S
};

struct ImportConfig {
  std::string db = "./asr.sqlite";
  bool replace = false;
  std::string environment;
  std::vector<std::string> files;
};

// Throw std::invalid_argument with a message for the user on a bad flag or value.
ServeConfig parse_serve_args(const std::vector<std::string>& args);
ImportConfig parse_import_args(const std::vector<std::string>& args);

std::string usage();

}  // namespace asr::server
