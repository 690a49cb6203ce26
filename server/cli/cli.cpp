#include "server/cli/cli.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "codec/did_you_mean.hpp"

namespace asr::server {

namespace {

constexpr const char* kVersion = "asr-server 0.1.0";
constexpr const char* kDbHelp =
    "the database: a SQLite file (created if missing), or postgresql://user@host:port/dbname "
    "for servers that share one PostgreSQL database";

struct CommandInfo {
  const char* name;
  const char* summary;
};
constexpr CommandInfo kCommands[] = {
    {"serve", "serve the API (/v1) and the viewer (/ui) on a SQLite database"},
    {"import", "import asr-ros files (ISM databases, worlds, objects, ROS maps) into a database"},
    {"seed", "import a manifest's files into a database that holds no scene categories yet"},
    {"sim-robot", "serve the simulated MILD of one environment over the robot protocol"},
    {"healthcheck", "exit 0 if a server answers /readyz (the Docker image's HEALTHCHECK)"},
    {"hash-token", "print the SHA-256 digest of an API token, for a line of --tokens FILE"},
};

// ---- values: decimal integers and finite numbers in a range, nothing CLI11 would also take
// (hex, octal, "nan", "inf") ----

CLI::Validator integer_in(long long min, long long max) {
  const std::string range = std::to_string(min) + "…" + std::to_string(max);
  return CLI::Validator(
      [min, max, range](std::string& text) -> std::string {
        long long v = 0;
        const char* end = text.data() + text.size();
        const auto [p, ec] = std::from_chars(text.data(), end, v);
        if (text.empty() || ec != std::errc() || p != end || v < min || v > max)
          return "'" + text + "' is not an integer in " + range;
        return "";
      },
      range);
}

CLI::Validator number_in(double min, double max) {
  std::ostringstream r;
  r << min << "…" << max;
  const std::string range = r.str();
  return CLI::Validator(
      [min, max, range](std::string& text) -> std::string {
        double v = 0;
        try {
          v = parse_numbers(text, "the value", 1, 1)[0];  // finite, as every number we read
        } catch (const std::invalid_argument&) {
          v = min - 1;  // reported below with the range
        }
        if (!(v >= min && v <= max)) return "'" + text + "' is not a number in " + range;
        return "";
      },
      range);
}

CLI::Validator number_list(std::size_t min_count, std::size_t max_count) {
  return CLI::Validator(
      [min_count, max_count](std::string& text) -> std::string {
        try {
          parse_numbers(text, "the value", min_count, max_count);
        } catch (const std::invalid_argument& e) {
          return e.what();
        }
        return "";
      },
      "");
}

template <typename T>
CLI::Option* option(CLI::App& app, const std::string& flag, T& value, const std::string& help,
                    const std::string& env = "") {
  CLI::Option* o = app.add_option(flag, value, help)->capture_default_str();
  if (!env.empty()) o->envname(env);
  return o;
}

template <typename T>
CLI::Option* int_option(CLI::App& app, const std::string& flag, T& value, long long min,
                        long long max, const std::string& env, const std::string& help) {
  return option(app, flag, value, help, env)->type_name("N")->check(integer_in(min, max));
}

CLI::Option* number_option(CLI::App& app, const std::string& flag, double& value, double min,
                           double max, const std::string& env, const std::string& help) {
  return option(app, flag, value, help, env)->type_name("X")->check(number_in(min, max));
}

CLI::Option* flag(CLI::App& app, const std::string& name, bool& value, const std::string& env,
                  const std::string& help) {
  return app.add_flag(name, value, help)->envname(env);
}

// ---- the commands' options ----

void add_serve_network(CLI::App& app, ServeConfig& c) {
  option(app, "--db", c.db, kDbHelp, "ASR_DB")->type_name("PATH|URL");
  option(app, "--host", c.host, "the address to listen on", "ASR_HOST")->type_name("HOST");
  int_option(app, "--port", c.port, 0, 65535, "ASR_PORT", "the port (0: any free port)");
  int_option(app, "--io-threads", c.io_threads, 1, 256, "ASR_IO_THREADS",
             "threads reading and writing sockets");
  int_option(app, "--workers", c.worker_threads, 0, 256, "ASR_WORKERS",
             "threads answering requests (0: 2 x cores, at least 4)");
  int_option(app, "--read-timeout", c.read_timeout_s, 1, 3600, "ASR_READ_TIMEOUT_S",
             "seconds a request may take to arrive");
  int_option(app, "--shutdown-grace", c.shutdown_grace_s, 0, 3600, "ASR_SHUTDOWN_GRACE_S",
             "seconds SIGTERM waits for running requests before stopping them");
  int_option(app, "--max-connections", c.max_connections, 0, 1000000, "ASR_MAX_CONNECTIONS",
             "connections open at once, beyond: 503 (0: the descriptor limit less a reserve)");
  int_option(app, "--max-queued", c.max_queued, 1, 1000000, "ASR_MAX_QUEUED",
             "requests waiting for a worker, beyond: 503 with Retry-After");
  option(app, "--cors-origin", c.cors_origin, "answer browsers of ORIGIN (or *) with CORS",
         "ASR_CORS_ORIGIN")
      ->type_name("ORIGIN");
  option(app, "--access-log", c.access_log, "one JSON line per request: - (stderr), off or FILE",
         "ASR_ACCESS_LOG")
      ->type_name("-|off|FILE");
  option(app, "--web-root", c.web_root, "the viewer's files (default: beside the binary)",
         "ASR_WEB_ROOT")
      ->type_name("DIR");
  option(app, "--seed", c.seed, "import MANIFEST first if the database holds no categories",
         "ASR_SEED")
      ->type_name("MANIFEST");
}

void add_serve_work(CLI::App& app, ServeConfig& c) {
  number_option(app, "--compute-deadline", c.compute_deadline_s, 0.001, 86400,
                "ASR_COMPUTE_DEADLINE_S",
                "seconds recognition, prediction, NBV and learning may take (503 beyond)");
  number_option(app, "--import-deadline", c.import_deadline_s, 0.001, 86400,
                "ASR_IMPORT_DEADLINE_S", "seconds an upload's import may take (503 beyond)");
  int_option(app, "--session-threads", c.session_threads, 1, 256, "ASR_SESSION_THREADS",
             "sessions stepping at the same time");
  int_option(app, "--max-sessions", c.max_sessions, 1, 10000000, "ASR_MAX_SESSIONS",
             "sessions stored (409 beyond)");
  int_option(app, "--max-running-sessions", c.max_running_sessions, 1, 100000,
             "ASR_MAX_RUNNING_SESSIONS", "sessions running at once (429 beyond)");
  number_option(app, "--session-retention-days", c.session_retention_days, 0, 36500,
                "ASR_SESSION_RETENTION_DAYS", "delete ended sessions older than this (0: keep)");
  option(app, "--instance-id", c.instance_id,
         "this server's name in the session leases of a shared (PostgreSQL) database "
         "(default: host-pid-random)",
         "ASR_INSTANCE_ID");
  number_option(app, "--session-lease-seconds", c.session_lease_s, 0.5, 3600,
                "ASR_SESSION_LEASE_SECONDS",
                "shared database: a running session whose server has not renewed its lease for "
                "this long is taken over by another server");
  app.add_flag_callback(
         "--no-resume", [&c] { c.resume = false; },
         "runs interrupted by a stop stay interrupted (default: they run on at start)")
      ->envname("ASR_NO_RESUME");
  int_option(app, "--disk-reserve-mb", c.disk_reserve_mb, 0, 4096, "ASR_DISK_RESERVE_MB",
             "a file kept beside the database, freed so that a DELETE works on a full disk");
}

void add_serve_streams(CLI::App& app, ServeConfig& c) {
  int_option(app, "--sse-heartbeat-ms", c.sse_heartbeat_ms, 100, 3600000, "ASR_SSE_HEARTBEAT_MS",
             "a comment on a quiet event stream after this many milliseconds");
  int_option(app, "--stream-write-timeout-ms", c.stream_write_timeout_ms, 100, 3600000,
             "ASR_STREAM_WRITE_TIMEOUT_MS",
             "drop a stream client that reads nothing for this long");
  int_option(app, "--stream-send-buffer", c.stream_send_buffer, 2048, 64 << 20,
             "ASR_STREAM_SEND_BUFFER", "bytes queued in the kernel for one stream client");
  int_option(app, "--max-event-streams", c.max_event_streams, 1, 100000, "ASR_MAX_EVENT_STREAMS",
             "event streams open at once (503 beyond)");
}

void add_serve_auth(CLI::App& app, ServeConfig& c) {
  option(app, "--tokens", c.tokens_file,
         "API tokens: lines 'read|operate|admin NAME SHA256-HEX' (see hash-token)",
         "ASR_TOKENS_FILE")
      ->type_name("FILE");
  flag(app, "--metrics-need-token", c.metrics_need_token, "ASR_METRICS_NEED_TOKEN",
       "/metrics needs a token too (/livez, /readyz and /ui never do)");
  flag(app, "--insecure", c.insecure, "ASR_INSECURE", "serve a non-loopback --host without tokens");
}

void add_serve(CLI::App& app, ServeConfig& c) {
  add_serve_network(*app.add_option_group("Network and limits"), c);
  add_serve_work(*app.add_option_group("Work and sessions"), c);
  add_serve_streams(*app.add_option_group("Event streams"), c);
  add_serve_auth(*app.add_option_group("Authentication"), c);
  if (const char* t = std::getenv("ASR_TOKENS")) c.tokens = t;
  app.footer(
      "Also ASR_TOKENS='ROLE:TOKEN,...' (plain tokens, hashed at start). Prints 'listening on "
      "HOST:PORT' once ready; SIGTERM or SIGINT drains and exits 0. Sessions and learning jobs "
      "that were running when the server stopped run on at start unless --no-resume. "
      "docs/API.md tells the rest.");
}

void add_import(CLI::App& app, ImportConfig& c) {
  option(app, "--db", c.db, kDbHelp, "ASR_DB")->type_name("PATH|URL");
  app.add_flag("--replace", c.replace, "replace categories already present (default: skip them)");
  option(app, "--environment", c.environment,
         "the environment a world file fills (default: its "
         "file name)")
      ->type_name("NAME");
  option(app, "--offset", c.offset, "metres added to every position (recording frame -> map)")
      ->type_name("X,Y,Z")
      ->check(number_list(3, 3));
  app.add_option("FILE", c.files,
                 "asr-ros ISM databases, world XML, bounding_box_corners.xml, .nv.txt, an "
                 "objects/ folder, ROS map .yaml")
      ->required();
  app.footer("Each file is imported in one transaction; a failed file stores nothing.");
}

void add_seed(CLI::App& app, SeedConfig& c) {
  option(app, "--db", c.db, kDbHelp, "ASR_DB")->type_name("PATH|URL");
  app.add_flag("--force", c.force, "import even if the database holds scene categories");
  app.add_option("MANIFEST", c.manifest,
                 "one import per line: [--environment NAME] [--offset X,Y,Z] [--replace] FILE...")
      ->required();
  app.footer(
      "All or nothing: the imports run on a copy that replaces the database only when all "
      "succeeded. make run seeds with data/demo-data.txt.");
}

// How the simulated robot errs (docs/ALGORITHMS.md "Simulated sensing").
void add_sim_sensing(CLI::App& app, SimRobotConfig& c) {
  option(app, "--detector", c.detector,
         "the detector's errors: perfect, or original (asr-ros's fake recognizer); the values "
         "below override it")
      ->type_name("PRESET")
      ->check(CLI::IsMember({"perfect", "original"}))
      ->group("Sensing");
  const auto value = [&app](const char* flag, std::optional<double>& v, double max,
                            const char* help) {
    app.add_option(flag, v, help)->type_name("X")->check(number_in(0, max))->group("Sensing");
  };
  value("--position-noise", c.position_noise_m, 0.5, "σ per axis of a detection's position, m");
  value("--orientation-noise", c.orientation_noise_rad, 1, "σ per axis of its orientation, rad");
  value("--invalid-pose-probability", c.invalid_pose_probability, 1,
        "a detection with a wrong pose");
  value("--miss-probability", c.miss_probability, 1, "a visible object missed");
  value("--edge-miss-probability", c.edge_miss_probability, 1,
        "added towards the edge of the view: · (1 − the planner's utility of the object)");
  value("--false-positive-rate", c.false_positive_rate, 1,
        "per detection request: one detection at a random place in the view");
  number_option(app, "--base-position-noise", c.base_position_noise_m, 0, 1, "",
                "σ per axis of where the base stops, m")
      ->group("Sensing");
  number_option(app, "--base-orientation-noise", c.base_orientation_noise_rad, 0, 1, "",
                "σ of the base's heading where it stops, rad")
      ->group("Sensing");
  number_option(app, "--ptu-noise", c.ptu_noise_rad, 0, 1, "", "σ of pan and tilt, rad")
      ->group("Sensing");
}

void add_sim_robot(CLI::App& app, SimRobotConfig& c) {
  option(app, "--environment", c.environment, "the environment of the database to simulate")
      ->type_name("NAME")
      ->required();
  option(app, "--db", c.db, kDbHelp, "ASR_DB")->type_name("PATH|URL");
  option(app, "--host", c.host, "the address to listen on")->type_name("HOST");
  int_option(app, "--port", c.port, 0, 65535, "", "the port (0: any free port)");
  option(app, "--start", c.start, "the robot's start in metres and radians")
      ->type_name("X,Y,THETA[,PAN,TILT]")
      ->check(number_list(3, 5));
  int_option(app, "--seed", c.seed, 0, 1LL << 53, "", "the seed of the simulator's randomness");
  number_option(app, "--time-scale", c.time_scale, 0, 100, "",
                "real seconds per simulated second of moves and detections (0: at once)");
  add_sim_sensing(app, c);
  app.footer("Serves api_spec/robot-protocol.yaml, for sessions with adapter \"http\".");
}

void add_healthcheck(CLI::App& app, HealthcheckConfig& c) {
  const char* port = std::getenv("ASR_PORT");
  c.url = std::string("http://127.0.0.1:") + (port && *port ? port : "8080") + "/readyz";
  option(app, "--url", c.url, "the URL that must answer 200 (default port: $ASR_PORT)")
      ->type_name("URL");
  number_option(app, "--timeout", c.timeout_s, 0.001, 3600, "", "seconds to wait");
}

void add_hash_token(CLI::App& app, HashTokenConfig& c) {
  app.add_option("TOKEN", c.token, "the token (-- before a token that begins with -)")
      ->required()
      ->check(CLI::Validator(
          [](std::string& t) { return t.empty() ? std::string("the token is empty") : ""; }, ""));
}

// ---- messages ----

std::string top_usage() {
  std::string s =
      "asr-server — Active Scene Recognition over HTTP/JSON\n\n"
      "Usage: asr-server COMMAND [OPTIONS]\n\nCommands:\n";
  for (const auto& c : kCommands) {
    std::string name = c.name;
    name.resize(std::max<std::size_t>(name.size() + 2, 14), ' ');
    s += "  " + name + c.summary + "\n";
  }
  s += "\n  asr-server COMMAND --help   the options of a command, with defaults and ASR_* "
       "variables\n"
       "  asr-server --version\n";
  return s;
}

// Every option of a command, those of its option groups included.
std::vector<const CLI::Option*> all_options(const CLI::App& app) {
  std::vector<const CLI::Option*> out = app.get_options();
  for (const CLI::App* group : app.get_subcommands([](const CLI::App*) { return true; })) {
    const auto inner = all_options(*group);
    out.insert(out.end(), inner.begin(), inner.end());
  }
  return out;
}

std::vector<std::string> option_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : all_options(app)) {
    for (const auto& l : o->get_lnames()) names.push_back("--" + l);
  }
  return names;
}

// The first unknown option of an ExtrasError, with the closest option name if there is one.
std::string unknown_option_message(const CLI::App& app) {
  const auto extras = app.remaining();
  if (extras.empty()) return "unexpected arguments";
  const std::string& first = extras.front();
  if (!first.starts_with("-")) return "unexpected argument '" + first + "'";
  const std::string word = first.substr(0, first.find('='));
  std::string m = "unknown option '" + word + "'";
  if (auto near = codec::closest_name(word, option_names(app)))
    m += " (did you mean " + *near + "?)";
  return m;
}

// CLI11's message, naming the ASR_* variable when the bad value came from one.
std::string value_message(const CLI::App& app, const CLI::ParseError& e,
                          const std::vector<std::string>& args) {
  std::string m = e.what();
  const std::string flag = m.substr(0, m.find(':'));
  for (const CLI::Option* o : all_options(app)) {
    if (o->get_name() != flag || o->get_envname().empty()) continue;
    const bool on_command_line = std::any_of(args.begin(), args.end(), [&](const std::string& a) {
      return a == flag || a.starts_with(flag + "=");
    });
    if (!on_command_line) m += " (from " + o->get_envname() + ")";
  }
  return m;
}

CliExit usage_error(const std::string& command, const std::string& message) {
  const std::string who = command.empty() ? "asr-server" : "asr-server " + command;
  return {2, who + ": " + message + "\nRun '" + who + " --help' for the options.\n"};
}

template <typename Config>
std::variant<CommandConfig, CliExit> parse_one(const std::string& name,
                                               void (*add)(CLI::App&, Config&),
                                               const std::vector<std::string>& args) {
  Config config;
  CLI::App app("", "asr-server " + name);
  for (const auto& c : kCommands) {
    if (c.name == name) app.description(std::string(c.summary) + ".");
  }
  app.get_formatter()->column_width(34);
  // An option given twice takes its last value (a wrapper script's defaults, then the user's).
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  add(app, config);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 consumes it from the end
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    return CliExit{0, app.help()};
  } catch (const CLI::ExtrasError&) {
    return usage_error(name, unknown_option_message(app));
  } catch (const CLI::ParseError& e) {
    return usage_error(name, value_message(app, e, args));
  }
  return CommandConfig{std::move(config)};
}

}  // namespace

std::variant<CommandConfig, CliExit> parse_command_line(const std::vector<std::string>& args) {
  if (args.empty()) return CliExit{2, top_usage()};
  const std::string& command = args[0];
  if (command == "--help" || command == "-h" || command == "help") return CliExit{0, top_usage()};
  if (command == "--version") return CliExit{0, std::string(kVersion) + "\n"};
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (command == "serve") return parse_one<ServeConfig>(command, add_serve, rest);
  if (command == "import") return parse_one<ImportConfig>(command, add_import, rest);
  if (command == "seed") return parse_one<SeedConfig>(command, add_seed, rest);
  if (command == "sim-robot") return parse_one<SimRobotConfig>(command, add_sim_robot, rest);
  if (command == "healthcheck") return parse_one<HealthcheckConfig>(command, add_healthcheck, rest);
  if (command == "hash-token") return parse_one<HashTokenConfig>(command, add_hash_token, rest);
  std::vector<std::string> names;
  for (const auto& c : kCommands) names.emplace_back(c.name);
  std::string m = "unknown command '" + command + "'";
  if (auto near = codec::closest_name(command, names)) m += " (did you mean " + *near + "?)";
  return CliExit{2, "asr-server: " + m + "\nRun 'asr-server --help' for the commands.\n"};
}

ImportConfig parse_import_args(const std::vector<std::string>& args) {
  auto r = parse_one<ImportConfig>("import", add_import, args);
  if (auto* exit = std::get_if<CliExit>(&r)) {
    std::string text = exit->text.substr(0, exit->text.find('\n'));
    const std::string prefix = "asr-server import: ";
    if (text.starts_with(prefix)) text = text.substr(prefix.size());
    throw std::invalid_argument(text);
  }
  return std::get<ImportConfig>(std::get<CommandConfig>(r));
}

}  // namespace asr::server
