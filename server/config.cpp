#include "server/config.hpp"

#include <cstdlib>
#include <stdexcept>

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
    else
      throw std::invalid_argument("unknown option '" + a + "' for serve");
  }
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
    else if (a.starts_with("--"))
      throw std::invalid_argument("unknown option '" + a + "' for import");
    else
      c.files.push_back(a);
  }
  if (c.files.empty()) throw std::invalid_argument("import needs at least one FILE");
  return c;
}

std::string usage() {
  return R"(asr-server — Active Scene Recognition over HTTP/JSON

Usage:
  asr-server serve [--db PATH] [--host HOST] [--port PORT] [--io-threads N] [--workers N]
                   [--read-timeout S] [--shutdown-grace S]
  asr-server import [--db PATH] [--replace] [--environment NAME] FILE...
  asr-server --help | --version

serve     Serves the API (see /v1/openapi.yaml). --port 0 picks a free port. Prints
          "listening on HOST:PORT" once ready. SIGTERM/SIGINT drain in-flight requests and
          exit 0.
import    Imports files into the database, each in one transaction. The kind is taken from
          the name and content: asr-ros ISM databases (.sqlite, current or legacy schema),
          world XML (object placements -> environment named --environment or the file stem),
          bounding_box_corners.xml, .nv.txt lines of sight, an asr-ros objects/ folder, and
          ROS map_server maps (.yaml + image -> environment occupancy grid).
          Categories already present are skipped unless --replace.

Environment: ASR_DB (default ./asr.sqlite), ASR_HOST (127.0.0.1), ASR_PORT (8080),
  ASR_IO_THREADS (2), ASR_WORKERS (2 x cores, at least 4), ASR_READ_TIMEOUT_S (30),
  ASR_SHUTDOWN_GRACE_S (20).
)";
}

}  // namespace asr::server
