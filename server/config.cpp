#include "server/config.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "engine/common/error.hpp"
#include "storage/import/text_numbers.hpp"

namespace asr::server {

namespace {

int to_int(const std::string& v, const std::string& name, int min, int max) {
  std::size_t used = 0;
  int n = 0;
  try {
    n = std::stoi(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty() || n < min || n > max) {
    throw std::invalid_argument(name + " must be an integer in " + std::to_string(min) + "…" +
                                std::to_string(max) + " (got '" + v + "')");
  }
  return n;
}

double to_double(const std::string& v, const std::string& name, double min, double max) {
  const double x = parse_numbers(v, name, 1, 1)[0];
  if (!(x >= min && x <= max))
    throw std::invalid_argument(name + " must be a number in " + std::to_string(min) + "…" +
                                std::to_string(max) + " (got '" + v + "')");
  return x;
}

const char* env(const char* name) {
  const char* v = std::getenv(name);
  return (v && *v) ? v : nullptr;
}

}  // namespace

ServeConfig parse_serve_args(const std::vector<std::string>& args) {
  ServeConfig c;
  if (auto* v = env("ASR_DB")) c.db = v;
  if (auto* v = env("ASR_HOST")) c.host = v;
  if (auto* v = env("ASR_PORT")) c.port = to_int(v, "ASR_PORT", 0, 65535);
  if (auto* v = env("ASR_IO_THREADS")) c.io_threads = to_int(v, "ASR_IO_THREADS", 1, 256);
  if (auto* v = env("ASR_WORKERS")) c.worker_threads = to_int(v, "ASR_WORKERS", 0, 256);
  if (auto* v = env("ASR_READ_TIMEOUT_S"))
    c.read_timeout_s = to_int(v, "ASR_READ_TIMEOUT_S", 1, 3600);
  if (auto* v = env("ASR_SHUTDOWN_GRACE_S")) {
    c.shutdown_grace_s = to_int(v, "ASR_SHUTDOWN_GRACE_S", 0, 3600);
  }
  if (auto* v = env("ASR_SESSION_THREADS"))
    c.session_threads = to_int(v, "ASR_SESSION_THREADS", 1, 256);
  if (auto* v = env("ASR_CORS_ORIGIN")) c.cors_origin = v;
  if (auto* v = env("ASR_SEED")) c.seed = v;
  if (auto* v = env("ASR_ACCESS_LOG")) c.access_log = v;
  if (auto* v = env("ASR_WEB_ROOT")) c.web_root = v;
  if (auto* v = env("ASR_TOKENS_FILE")) c.tokens_file = v;
  if (auto* v = env("ASR_TOKENS")) c.tokens = v;
  if (auto* v = env("ASR_COMPUTE_DEADLINE_S"))
    c.compute_deadline_s = to_double(v, "ASR_COMPUTE_DEADLINE_S", 0.001, 86400);
  if (auto* v = env("ASR_IMPORT_DEADLINE_S"))
    c.import_deadline_s = to_double(v, "ASR_IMPORT_DEADLINE_S", 0.001, 86400);
  if (auto* v = env("ASR_MAX_QUEUED")) c.max_queued = to_int(v, "ASR_MAX_QUEUED", 1, 1000000);
  if (auto* v = env("ASR_MAX_CONNECTIONS"))
    c.max_connections = to_int(v, "ASR_MAX_CONNECTIONS", 0, 1000000);
  if (auto* v = env("ASR_SSE_HEARTBEAT_MS"))
    c.sse_heartbeat_ms = to_int(v, "ASR_SSE_HEARTBEAT_MS", 100, 3600000);
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
      return args[++i];
    };
    if (a == "--db")
      c.db = value();
    else if (a == "--host")
      c.host = value();
    else if (a == "--port")
      c.port = to_int(value(), "--port", 0, 65535);
    else if (a == "--io-threads")
      c.io_threads = to_int(value(), "--io-threads", 1, 256);
    else if (a == "--workers")
      c.worker_threads = to_int(value(), "--workers", 0, 256);
    else if (a == "--read-timeout")
      c.read_timeout_s = to_int(value(), "--read-timeout", 1, 3600);
    else if (a == "--shutdown-grace")
      c.shutdown_grace_s = to_int(value(), "--shutdown-grace", 0, 3600);
    else if (a == "--session-threads")
      c.session_threads = to_int(value(), "--session-threads", 1, 256);
    else if (a == "--cors-origin")
      c.cors_origin = value();
    else if (a == "--access-log")
      c.access_log = value();
    else if (a == "--seed")
      c.seed = value();
    else if (a == "--web-root")
      c.web_root = value();
    else if (a == "--sse-heartbeat-ms")
      c.sse_heartbeat_ms = to_int(value(), "--sse-heartbeat-ms", 100, 3600000);
    else if (a == "--stream-write-timeout-ms")
      c.stream_write_timeout_ms = to_int(value(), "--stream-write-timeout-ms", 100, 3600000);
    else if (a == "--stream-send-buffer")
      c.stream_send_buffer = to_int(value(), "--stream-send-buffer", 2048, 64 << 20);
    else if (a == "--compute-deadline")
      c.compute_deadline_s = to_double(value(), "--compute-deadline", 0.001, 86400);
    else if (a == "--import-deadline")
      c.import_deadline_s = to_double(value(), "--import-deadline", 0.001, 86400);
    else if (a == "--tokens")
      c.tokens_file = value();
    else if (a == "--metrics-need-token")
      c.metrics_need_token = true;
    else if (a == "--insecure")
      c.insecure = true;
    else if (a == "--max-sessions")
      c.max_sessions = to_int(value(), "--max-sessions", 1, 10000000);
    else if (a == "--max-running-sessions")
      c.max_running_sessions = to_int(value(), "--max-running-sessions", 1, 100000);
    else if (a == "--session-retention-days")
      c.session_retention_days = to_double(value(), "--session-retention-days", 0, 36500);
    else if (a == "--max-queued")
      c.max_queued = to_int(value(), "--max-queued", 1, 1000000);
    else if (a == "--max-event-streams")
      c.max_event_streams = to_int(value(), "--max-event-streams", 1, 100000);
    else if (a == "--max-connections")
      c.max_connections = to_int(value(), "--max-connections", 0, 1000000);
    else if (a == "--no-resume")
      c.resume = false;
    else if (a == "--disk-reserve-mb")
      c.disk_reserve_mb = to_int(value(), "--disk-reserve-mb", 0, 4096);
    else
      throw std::invalid_argument("unknown option '" + a + "' for serve");
  }
  return c;
}

std::vector<double> parse_numbers(const std::string& text, const std::string& what,
                                  std::size_t min_count, std::size_t max_count) {
  std::vector<double> out;
  try {
    out = storage::parse_numbers(text, ",", what);  // the importers' number lists
  } catch (const InvalidArgument& e) {
    throw std::invalid_argument(e.what());
  }
  if (out.size() < min_count || out.size() > max_count)
    throw std::invalid_argument(what + " needs " + std::to_string(min_count) + " to " +
                                std::to_string(max_count) + " comma-separated numbers");
  return out;
}

HealthcheckConfig parse_healthcheck_args(const std::vector<std::string>& args) {
  HealthcheckConfig c;
  const char* port = env("ASR_PORT");
  c.url = std::string("http://127.0.0.1:") + (port ? port : "8080") + "/readyz";
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--url" && i + 1 < args.size())
      c.url = args[++i];
    else if (a == "--timeout" && i + 1 < args.size())
      c.timeout_s = parse_numbers(args[++i], "--timeout", 1, 1)[0];
    else
      throw std::invalid_argument("unknown option '" + a + "' for healthcheck");
  }
  return c;
}

SimRobotConfig parse_sim_robot_args(const std::vector<std::string>& args) {
  SimRobotConfig c;
  if (auto* v = env("ASR_DB")) c.db = v;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
      return args[++i];
    };
    if (a == "--db")
      c.db = value();
    else if (a == "--host")
      c.host = value();
    else if (a == "--port")
      c.port = to_int(value(), "--port", 0, 65535);
    else if (a == "--environment")
      c.environment = value();
    else if (a == "--start")
      c.start = value();
    else if (a == "--seed")
      c.seed = static_cast<std::uint64_t>(to_int(value(), "--seed", 0, 1 << 30));
    else if (a == "--time-scale") {
      c.time_scale = parse_numbers(value(), "--time-scale", 1, 1)[0];
      if (c.time_scale < 0 || c.time_scale > 100)
        throw std::invalid_argument("--time-scale must be in 0…100");
    } else
      throw std::invalid_argument("unknown option '" + a + "' for sim-robot");
  }
  if (c.environment.empty()) throw std::invalid_argument("sim-robot needs --environment NAME");
  parse_numbers(c.start, "--start", 3, 5);
  return c;
}

ImportConfig parse_import_args(const std::vector<std::string>& args) {
  ImportConfig c;
  if (auto* v = env("ASR_DB")) c.db = v;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
      return args[++i];
    };
    if (a == "--db")
      c.db = value();
    else if (a == "--replace")
      c.replace = true;
    else if (a == "--environment")
      c.environment = value();
    else if (a == "--offset")
      c.offset = value();
    else if (a.starts_with("--"))
      throw std::invalid_argument("unknown option '" + a + "' for import");
    else
      c.files.push_back(a);
  }
  if (c.files.empty()) throw std::invalid_argument("import needs at least one FILE");
  return c;
}

SeedConfig parse_seed_args(const std::vector<std::string>& args) {
  SeedConfig c;
  if (auto* v = env("ASR_DB")) c.db = v;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--db") {
      if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
      c.db = args[++i];
    } else if (a == "--force") {
      c.force = true;
    } else if (a.starts_with("--")) {
      throw std::invalid_argument("unknown option '" + a + "' for seed");
    } else if (c.manifest.empty()) {
      c.manifest = a;
    } else {
      throw std::invalid_argument("seed takes one MANIFEST (got '" + c.manifest + "' and '" + a +
                                  "')");
    }
  }
  if (c.manifest.empty()) throw std::invalid_argument("seed needs a MANIFEST");
  return c;
}

storage::ImportOptions import_options(const ImportConfig& config) {
  storage::ImportOptions o;
  o.replace = config.replace;
  o.environment = config.environment;
  if (!config.offset.empty()) {
    try {
      o.offset = storage::parse_offset(config.offset, "--offset");
    } catch (const InvalidArgument& e) {
      throw std::invalid_argument(e.what());
    }
  }
  return o;
}

std::vector<storage::SeedStep> read_seed_manifest(const std::string& manifest_path) {
  namespace fs = std::filesystem;
  std::ifstream in(manifest_path);
  if (!in) throw std::invalid_argument("cannot read the manifest '" + manifest_path + "'");
  const fs::path base = fs::path(manifest_path).parent_path();
  std::vector<storage::SeedStep> steps;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string where = manifest_path + ":" + std::to_string(number) + ": ";
    std::istringstream words(line);
    std::vector<std::string> args;
    for (std::string w; words >> w;) args.push_back(w);
    if (args.empty() || args[0].starts_with("#")) continue;
    try {
      for (const auto& a : args) {
        if (a == "--db") throw std::invalid_argument("--db has no place in a manifest");
      }
      ImportConfig c = parse_import_args(args);
      storage::SeedStep step{import_options(c), {}};
      for (const auto& f : c.files) {
        const fs::path p = base / f;
        if (!fs::exists(p)) throw std::invalid_argument("'" + p.string() + "' does not exist");
        step.paths.push_back(p.string());
      }
      steps.push_back(std::move(step));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + e.what());
    }
  }
  return steps;
}

namespace {

constexpr const char* kServeUsage =
    R"(  asr-server serve [--db PATH] [--host HOST] [--port PORT] [--io-threads N] [--workers N]
                   [--read-timeout S] [--shutdown-grace S] [--session-threads N]
                   [--cors-origin ORIGIN] [--access-log -|off|FILE] [--seed MANIFEST]
                   [--web-root DIR] [--sse-heartbeat-ms MS] [--stream-write-timeout-ms MS]
                   [--stream-send-buffer BYTES] [--max-event-streams N] [--max-queued N]
                   [--compute-deadline S] [--import-deadline S] [--max-sessions N]
                   [--max-running-sessions N] [--session-retention-days D] [--tokens FILE]
                   [--metrics-need-token] [--insecure] [--max-connections N] [--no-resume]
                   [--disk-reserve-mb N]
      Serves the API (see /v1/openapi.yaml) and the viewer at /ui (its files from --web-root,
      by default the `web` folder beside the binary or its installed share folder). --seed imports MANIFEST first if the database
      holds no scene categories (as `asr-server seed`; the Docker image seeds the demo data). --cors-origin answers browsers of ORIGIN (or
      "*") with CORS headers and preflights (off by default). --access-log writes one JSON
      line per request to stderr (-, the default), a file, or nowhere (off). --port 0 picks a free port. Prints
      "listening on HOST:PORT" once ready. SIGTERM/SIGINT drain in-flight requests and
      exit 0. Event streams send a heartbeat comment after --sse-heartbeat-ms of quiet
      (15000); a client that does not read for --stream-write-timeout-ms (30000) is dropped,
      with at most --stream-send-buffer (65536) bytes queued for it in the kernel;
      at most --max-event-streams (1000) are open at once. /livez, /readyz and /metrics
      are answered on the io threads, never behind work; more than --max-queued (256)
      requests waiting for a worker are refused with 503 and Retry-After. Recognition,
      prediction, next-best-view and learning stop after --compute-deadline seconds (60),
      imports after --import-deadline seconds (600), with a 503 naming the limit and
      nothing stored; after --shutdown-grace running requests are stopped.
      At most --max-sessions (10000) sessions are stored (409 beyond) and
      --max-running-sessions (64) run at once (429 beyond); with --session-retention-days,
      ended sessions older than that are deleted. --tokens FILE (or ASR_TOKENS_FILE; lines
      "read|operate|admin NAME SHA256-HEX", digests from `asr-server hash-token`) and
      ASR_TOKENS ("ROLE:TOKEN,...") turn on authentication (Authorization: Bearer TOKEN; 401
      and 403 problems); /livez, /readyz and the viewer's files stay open, /metrics too
      unless --metrics-need-token. Without tokens the server refuses a non-loopback --host
      unless --insecure. At most --max-connections connections are open at once (0, the
      default: the descriptor limit less a reserve); beyond, a 503 and the connection closes.
      Sessions whose run was in progress when the server stopped or was killed run on once it
      has started, unless --no-resume (they then show interrupted: true until run).
      --disk-reserve-mb (16) keeps a file of that size beside the database, released when a
      DELETE finds the disk full, so that space can always be freed through the API.
)";

constexpr const char* kImportUsage =
    R"(  asr-server import [--db PATH] [--replace] [--environment NAME] [--offset X,Y,Z] FILE...
      Imports files into the database, each in one transaction. The kind is taken from
      the name and content: asr-ros ISM databases (.sqlite, current or legacy schema),
      world XML (object placements -> environment named --environment or the file stem),
      bounding_box_corners.xml, .nv.txt lines of sight, an asr-ros objects/ folder, and
      ROS map_server maps (.yaml + image -> environment occupancy grid).
      Categories already present are skipped (and listed) unless --replace.
      --offset X,Y,Z (metres) is added to every recorded and placed position: it moves a
      recording and its world from the frame they were recorded in into the map frame.
)";

constexpr const char* kSeedUsage = R"(  asr-server seed [--db PATH] [--force] MANIFEST
      Imports every file MANIFEST lists (one import per line:
      "[--environment NAME] [--offset X,Y,Z] FILE...", the arguments of `import`, paths
      relative to the manifest) if the database holds
      no scene categories yet; otherwise says so and changes nothing (--force imports
      anyway). All or nothing: the imports run on a copy that replaces the database only
      when all succeeded. `make run` seeds with data/demo-data.txt.
)";

constexpr const char* kSimRobotUsage =
    R"(  asr-server sim-robot --environment NAME [--db PATH] [--host HOST] [--port PORT]
                   [--start X,Y,THETA[,PAN,TILT]] [--seed N] [--time-scale X]
      Serves the simulated MILD in the environment NAME of the database over the robot
      protocol (api_spec/robot-protocol.yaml), for sessions with adapter "http" and for
      testing robot bridges. --start in metres and radians (default 0,0,0,0,0); --port
      defaults to 8090 (0 picks a free port); --time-scale X makes moves and detections take
      X times their simulated seconds of real time (default 0: at once).
)";

constexpr const char* kHealthcheckUsage = R"(  asr-server healthcheck [--url URL] [--timeout S]
      Exits 0 if the server answers 200 at URL (default http://127.0.0.1:$ASR_PORT/readyz),
      1 otherwise: the Docker image's HEALTHCHECK (the image has no curl).
)";

constexpr const char* kHashTokenUsage = R"(  asr-server hash-token [--] TOKEN
      Prints the SHA-256 digest of TOKEN, for a line of the --tokens file (-- before a
      token that begins with '-').
)";

constexpr const char* kEnvironmentUsage = R"(
Environment: ASR_DB (default ./asr.sqlite), ASR_HOST (127.0.0.1), ASR_PORT (8080),
  ASR_IO_THREADS (2), ASR_WORKERS (2 x cores, at least 4), ASR_READ_TIMEOUT_S (30),
  ASR_SHUTDOWN_GRACE_S (20), ASR_SESSION_THREADS (4), ASR_CORS_ORIGIN (none),
  ASR_ACCESS_LOG (-), ASR_SEED (none), ASR_TOKENS_FILE, ASR_TOKENS (none). Flags override them.
)";

}  // namespace

std::string usage() {
  return std::string("asr-server — Active Scene Recognition over HTTP/JSON\n\nUsage:\n") +
         kServeUsage + kImportUsage + kSeedUsage + kSimRobotUsage + kHealthcheckUsage +
         kHashTokenUsage + "  asr-server --help | --version | COMMAND --help\n" + kEnvironmentUsage;
}

std::string command_usage(const std::string& command) {
  const char* text = command == "serve"         ? kServeUsage
                     : command == "import"      ? kImportUsage
                     : command == "seed"        ? kSeedUsage
                     : command == "sim-robot"   ? kSimRobotUsage
                     : command == "healthcheck" ? kHealthcheckUsage
                     : command == "hash-token"  ? kHashTokenUsage
                                                : nullptr;
  if (!text) return "";
  return std::string("Usage:\n") + text + kEnvironmentUsage;
}

}  // namespace asr::server
