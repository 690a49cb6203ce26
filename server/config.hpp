#pragma once
// Command-line and environment configuration of asr-server. Flags override ASR_* variables,
// which override the defaults.
#include <cstdint>
#include <string>
#include <vector>

#include "storage/import/seed.hpp"

namespace asr::server {

struct ServeConfig {
  std::string db = "./asr.sqlite";  // ASR_DB
  std::string host = "127.0.0.1";   // ASR_HOST
  int port = 8080;                  // ASR_PORT (0 = any free port)
  int io_threads = 2;               // ASR_IO_THREADS
  int worker_threads = 0;           // ASR_WORKERS (0 = 2 × cores, at least 4)
  int read_timeout_s = 30;          // ASR_READ_TIMEOUT_S
  int shutdown_grace_s = 20;        // ASR_SHUTDOWN_GRACE_S
  int session_threads = 4;          // ASR_SESSION_THREADS: sessions stepping at the same time
  std::string cors_origin;          // ASR_CORS_ORIGIN: "" = no CORS, "*" or an origin
  std::string access_log = "-";     // ASR_ACCESS_LOG: "-" = stderr, "off", or a file to append to
  std::string seed;      // ASR_SEED: a seed manifest imported first if the database is empty
  std::string web_root;  // ASR_WEB_ROOT: the viewer's files ("" = found beside the binary)
  int sse_heartbeat_ms = 15000;  // ASR_SSE_HEARTBEAT_MS
  int stream_write_timeout_ms = 30000;
  int stream_send_buffer = 64 * 1024;
  int max_event_streams = 1000;
  int max_queued = 256;
  int max_sessions = 10000;
  int max_running_sessions = 64;
  double session_retention_days = 0;
  std::string tokens_file;          // ASR_TOKENS_FILE: "ROLE NAME SHA256-HEX" lines
  std::string tokens;               // ASR_TOKENS: "ROLE:TOKEN,..." (plain, hashed at start)
  bool metrics_need_token = false;  // --metrics-need-token
  bool insecure = false;            // --insecure: no tokens on a non-loopback address
  double compute_deadline_s = 60;   // ASR_COMPUTE_DEADLINE_S: recognize, predict, NBV, learning
  double import_deadline_s = 600;   // ASR_IMPORT_DEADLINE_S: POST /v1/imports
  bool resume = true;               // --no-resume: interrupted runs stay interrupted at start
  int max_connections = 0;          // ASR_MAX_CONNECTIONS: open connections (0 = from the fd limit)
  int disk_reserve_mb = 16;         // --disk-reserve-mb: kept beside the database for deletes
};

struct HealthcheckConfig {
  std::string url;  // default http://127.0.0.1:$ASR_PORT/readyz
  double timeout_s = 3.0;
};

struct SimRobotConfig {
  std::string db = "./asr.sqlite";  // ASR_DB
  std::string host = "127.0.0.1";
  int port = 8090;  // 0 = any free port
  std::string environment;
  std::string start = "0,0,0,0,0";  // x,y,theta[,pan,tilt] in metres and radians
  std::uint64_t seed = 1;
  double time_scale = 0.0;
};

struct ImportConfig {
  std::string db = "./asr.sqlite";
  bool replace = false;
  std::string environment;
  std::string offset;  // "x,y,z" (storage::parse_offset); "" = none
  std::vector<std::string> files;
};

struct SeedConfig {
  std::string db = "./asr.sqlite";
  bool force = false;    // import even when the database already holds scene categories
  std::string manifest;  // see storage/import/seed.hpp
};

// Throw std::invalid_argument with a message for the user on a bad flag or value.
ServeConfig parse_serve_args(const std::vector<std::string>& args);
ImportConfig parse_import_args(const std::vector<std::string>& args);
SeedConfig parse_seed_args(const std::vector<std::string>& args);
SimRobotConfig parse_sim_robot_args(const std::vector<std::string>& args);
HealthcheckConfig parse_healthcheck_args(const std::vector<std::string>& args);
// "x,y,theta[,pan,tilt]" (throws std::invalid_argument naming `what`).
std::vector<double> parse_numbers(const std::string& text, const std::string& what,
                                  std::size_t min_count, std::size_t max_count);

// The options an import command line asks for (throws std::invalid_argument for a bad offset).
storage::ImportOptions import_options(const ImportConfig& config);

// A seed manifest: one import per line, written as the arguments of `asr-server import`
// ("[--environment NAME] [--offset X,Y,Z] [--replace] FILE..."), paths relative to the manifest's
// folder; blank lines and lines starting with # are skipped. Throws std::invalid_argument naming
// MANIFEST:LINE for a malformed line or a file that does not exist.
std::vector<storage::SeedStep> read_seed_manifest(const std::string& manifest_path);

// The whole program's usage, and one command's ("" if there is no such command).
std::string usage();
std::string command_usage(const std::string& command);

}  // namespace asr::server
