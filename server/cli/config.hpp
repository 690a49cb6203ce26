#pragma once
// What each command of asr-server is configured with (read from the command line and the ASR_*
// variables by server/cli/cli.hpp), and the seed manifest.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "robot_adapters/sim/sensing.hpp"
#include "storage/import/seed.hpp"

namespace asr::server {

// The defaults are here, once; server/cli/cli.cpp gives each field its flag, variable and help.
struct ServeConfig {
  std::string db = "./asr.sqlite";
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port
  int io_threads = 2;
  int worker_threads = 0;  // 0: 2 x cores, at least 4
  int read_timeout_s = 30;
  int shutdown_grace_s = 20;
  int session_threads = 4;
  std::string cors_origin;       // "": no CORS; "*" or an origin
  std::string access_log = "-";  // "-": stderr, "off", or a file to append to
  std::string seed;              // a seed manifest imported first if the database is empty
  std::string web_root;          // "": found beside the binary
  int sse_heartbeat_ms = 15000;
  int stream_write_timeout_ms = 30000;
  int stream_send_buffer = 64 * 1024;
  int max_event_streams = 1000;
  int max_queued = 256;
  int max_sessions = 10000;
  int max_running_sessions = 64;
  double session_retention_days = 0;  // 0: keep ended sessions
  std::string instance_id;            // "": host-pid-random (servers sharing a database)
  double session_lease_s = 10;        // a running session's lease (servers sharing a database)
  std::string tokens_file;            // "ROLE NAME SHA256-HEX" lines
  std::string tokens;                 // "ROLE:TOKEN,..." (plain, hashed at start)
  bool metrics_need_token = false;
  bool insecure = false;  // no tokens on a non-loopback address
  double compute_deadline_s = 60;
  double import_deadline_s = 600;
  bool resume = true;
  int max_connections = 0;  // 0: from the descriptor limit
  int disk_reserve_mb = 16;
};

struct HealthcheckConfig {
  std::string url;  // default http://127.0.0.1:$ASR_PORT/readyz
  double timeout_s = 3.0;
};

struct SimRobotConfig {
  std::string db = "./asr.sqlite";
  std::string host = "127.0.0.1";
  int port = 8090;  // 0 = any free port
  std::string environment;
  std::string start = "0,0,0,0,0";  // x,y,theta[,pan,tilt] in metres and radians
  std::uint64_t seed = 1;
  double time_scale = 0.0;
  // The detector's errors: a preset, then the values given override it (sensing.hpp).
  std::string detector{
      robot_adapters::kDetectorPresetNames.name(robot_adapters::kDefaultDetectorPreset)};
  std::optional<double> position_noise_m, orientation_noise_rad, invalid_pose_probability,
      miss_probability, edge_miss_probability, false_positive_rate;
  double base_position_noise_m = 0.0, base_orientation_noise_rad = 0.0, ptu_noise_rad = 0.0;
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

}  // namespace asr::server
