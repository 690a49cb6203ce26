// asr-server: parses options, wires storage, application and HTTP server, runs. The one
// top-level catch of the program lives here.
#include <signal.h>
#include <sys/resource.h>

#include <algorithm>
#include <boost/asio/ip/tcp.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "engine/common/error.hpp"
#include "robot_adapters/http/http_transport.hpp"
#include "server/api/app.hpp"
#include "server/api/session_record.hpp"
#include "server/cli/allocator.hpp"
#include "server/cli/cli.hpp"
#include "server/http/auth.hpp"
#include "server/http/digest.hpp"
#include "server/http/http_conventions.hpp"
#include "server/http/http_server.hpp"
#include "server/http/problem.hpp"
#include "server/http/static_files.hpp"
#include "server/sim/sim_robot_service.hpp"
#include "storage/database.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/seed.hpp"
#include "storage/postgres.hpp"

namespace {

int seed(const asr::server::SeedConfig& cfg);

// The descriptors the process may open, raised to the hard limit; connections get all but a
// reserve for the database, uploads, robot calls and logs.
int default_max_connections() {
  rlimit r{};
  if (::getrlimit(RLIMIT_NOFILE, &r) != 0) return 1000;
  const rlim_t cap = 1 << 20;
  if (r.rlim_cur < std::min(r.rlim_max, cap)) {
    r.rlim_cur = std::min(r.rlim_max, cap);
    ::setrlimit(RLIMIT_NOFILE, &r);
    ::getrlimit(RLIMIT_NOFILE, &r);
  }
  constexpr long kReserve = 128;
  return static_cast<int>(
      std::max<long>(16, static_cast<long>(std::min(r.rlim_cur, cap)) - kReserve));
}

// One JSON line per request to stderr, a file, or nowhere.
std::function<void(const std::string&)> access_log(const std::string& where) {
  if (where == "off") return {};
  auto mutex = std::make_shared<std::mutex>();
  std::shared_ptr<std::ofstream> file;
  if (where != "-") {
    file = std::make_shared<std::ofstream>(where, std::ios::app);
    if (!*file) throw std::runtime_error("cannot open the access log '" + where + "'");
  }
  return [mutex, file](const std::string& line) {
    std::lock_guard lock(*mutex);
    std::ostream& out = file ? static_cast<std::ostream&>(*file) : std::cerr;
    out << line << '\n';
    out.flush();
  };
}

asr::server::AppOptions app_options(const asr::server::ServeConfig& cfg) {
  asr::server::AppOptions options;
  options.sessions.threads = cfg.session_threads;
  options.sessions.max_sessions = cfg.max_sessions;
  options.sessions.max_running_sessions = cfg.max_running_sessions;
  options.sessions.retention_days = cfg.session_retention_days;
  options.sessions.fleet = {cfg.instance_id, cfg.session_lease_s};
  options.cors_origin = cfg.cors_origin;
  options.sse_heartbeat = std::chrono::milliseconds(cfg.sse_heartbeat_ms);
  options.max_event_streams = cfg.max_event_streams;
  options.web_root = cfg.web_root.empty() ? asr::server::default_web_root() : cfg.web_root;
  options.auth = asr::server::Authenticator::load(cfg.tokens_file, cfg.tokens);
  options.metrics_need_token = cfg.metrics_need_token;
  if (!options.auth.enabled() && !asr::server::is_loopback_host(cfg.host) && !cfg.insecure)
    throw std::invalid_argument(
        "refusing to serve " + cfg.host +
        " without API tokens: set --tokens FILE or ASR_TOKENS, or pass --insecure");
  options.access_log = access_log(cfg.access_log);
  return options;
}

asr::server::HttpServerOptions http_options(const asr::server::ServeConfig& cfg,
                                            asr::server::App& app) {
  asr::server::HttpServerOptions opt;
  opt.host = cfg.host;
  opt.port = static_cast<unsigned short>(cfg.port);
  opt.io_threads = cfg.io_threads;
  opt.worker_threads = cfg.worker_threads > 0
                           ? cfg.worker_threads
                           : std::max(4, 2 * static_cast<int>(std::thread::hardware_concurrency()));
  opt.read_timeout = std::chrono::seconds(cfg.read_timeout_s);
  opt.shutdown_grace = std::chrono::seconds(cfg.shutdown_grace_s);
  opt.stream_write_timeout = std::chrono::milliseconds(cfg.stream_write_timeout_ms);
  opt.stream_send_buffer = cfg.stream_send_buffer;
  opt.body_limit = [&app](const std::string& m, const std::string& p) {
    return app.body_limit(m, p);
  };
  opt.answer_inline = [](const std::string& m, const std::string& p) {
    return asr::server::answered_inline(m, p);
  };
  opt.max_queued = static_cast<std::size_t>(cfg.max_queued);
  opt.max_connections = cfg.max_connections > 0 ? cfg.max_connections : default_max_connections();
  const auto ms = [](double s) {
    return std::chrono::milliseconds(static_cast<long long>(s * 1000));
  };
  opt.compute_deadline = [compute = ms(cfg.compute_deadline_s), import = ms(cfg.import_deadline_s)](
                             const std::string& m, const std::string& p) {
    switch (asr::server::route_deadline(m, p)) {
      case asr::server::RouteDeadline::Compute:
        return compute;
      case asr::server::RouteDeadline::Import:
        return import;
      case asr::server::RouteDeadline::None:
        break;
    }
    return std::chrono::milliseconds(0);
  };
  opt.error_response = [](int status, const std::string& detail) {
    return asr::server::problem(status, detail);
  };
  return opt;
}

void announce(const asr::server::ServeConfig& cfg, const asr::server::AppOptions& options,
              unsigned short port) {
  std::cout << "listening on " << cfg.host << ":" << port << std::endl;
  if (options.auth.enabled())
    std::cerr << "asr-server: authentication on (" << options.auth.tokens().size() << " API tokens)"
              << std::endl;
  else
    std::cerr << "asr-server: authentication off: every client that reaches " << cfg.host
              << " may read and change everything (see --tokens)" << std::endl;
  if (options.web_root.empty())
    std::cerr << "asr-server: no viewer files found; /ui is off (see --web-root)" << std::endl;
  else
    std::cerr << "asr-server: viewer at http://" << cfg.host << ":" << port << "/ui/ (from "
              << options.web_root << ")" << std::endl;
}

// Why host:port cannot be listened on now (busy, not an address of this machine), or nothing;
// port 0 (any free one) always can. Checked before anything is created, so that a busy port
// fails without a database or its folders left behind.
std::optional<std::string> port_problem(const std::string& host, int port) {
  if (port == 0) return std::nullopt;
  boost::asio::io_context io;
  boost::asio::ip::tcp::acceptor acceptor(io);
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(host, ec);
  if (ec) return std::nullopt;  // a host name: the server resolves it and says what fails
  const boost::asio::ip::tcp::endpoint endpoint(address, static_cast<unsigned short>(port));
  acceptor.open(endpoint.protocol(), ec);
  if (!ec) acceptor.set_option(boost::asio::socket_base::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (!ec) return std::nullopt;
  return "cannot listen on " + host + ":" + std::to_string(port) + ": " + ec.message();
}

int serve(const asr::server::ServeConfig& cfg) {
  if (const auto why = port_problem(cfg.host, cfg.port)) {
    std::cerr << "asr-server: " << *why << " (nothing created; --port picks another)" << std::endl;
    return 1;
  }
  if (!cfg.seed.empty()) {  // first start of an image: the demo data into an empty database
    asr::server::SeedConfig s;
    s.db = cfg.db;
    s.manifest = cfg.seed;
    if (seed(s) != 0) return 1;
  }
  asr::storage::Database db(cfg.db);
  db.keep_reserve(static_cast<std::uint64_t>(cfg.disk_reserve_mb) << 20);
  const asr::server::AppOptions options = app_options(cfg);
  asr::server::App app(db, options);
  if (const int n = app.sessions().migrate_records(); n > 0)
    std::cerr << "asr-server: " << n << " session records migrated to version "
              << asr::server::kSessionRecordVersion << std::endl;
  asr::server::HttpServer server(
      http_options(cfg, app), [&app](const asr::server::HttpRequest& r) { return app.handle(r); });
  app.set_http_counters([&server] { return server.counters(); });
  announce(cfg, options, server.start(/*handle_signals=*/true));
  app.jobs().recover(cfg.resume);
  app.sessions().resume_interrupted(cfg.resume);
  server.run();
  std::cerr << "asr-server: stopped" << std::endl;
  return 0;
}

int healthcheck(const asr::server::HealthcheckConfig& cfg) {
  try {
    const auto url = asr::robot_adapters::HttpUrl::parse(cfg.url);
    const std::string path = url.base.empty() ? "/" : url.base;
    auto u = url;
    u.base = "";
    const auto a = asr::robot_adapters::http_exchange(
        u, {"GET", path, "", {}},
        std::chrono::milliseconds(static_cast<long long>(cfg.timeout_s * 1000)));
    if (a.status == 200) return 0;
    std::cerr << "healthcheck: " << cfg.url << " answered " << a.status << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "healthcheck: " << cfg.url << ": " << e.what() << std::endl;
  }
  return 1;
}

// --detector's preset with the values given on the command line instead of its own.
asr::robot_adapters::DetectorModel sim_detector(const asr::server::SimRobotConfig& cfg) {
  using asr::robot_adapters::kDetectorPresetNames;
  auto d = asr::robot_adapters::detector_preset(
      kDetectorPresetNames.parse(cfg.detector)
          .value_or(asr::robot_adapters::kDefaultDetectorPreset));
  for (const auto& [given, field] :
       {std::pair{cfg.position_noise_m, &d.position_noise_m},
        std::pair{cfg.orientation_noise_rad, &d.orientation_noise_rad},
        std::pair{cfg.invalid_pose_probability, &d.invalid_pose_probability},
        std::pair{cfg.miss_probability, &d.miss_probability},
        std::pair{cfg.edge_miss_probability, &d.edge_miss_probability},
        std::pair{cfg.false_positive_rate, &d.false_positive_rate}}) {
    if (given) *field = *given;
  }
  return d;
}

// A command that only reads the database never creates one: a missing file is named.
bool database_exists(const std::string& command, const std::string& path) {
  if (asr::storage::is_postgres_url(path) || std::filesystem::exists(path)) return true;
  std::cerr << "asr-server " << command << ": no database at " << path
            << " (--db or ASR_DB names it; `asr-server import` or `make run` creates one)"
            << std::endl;
  return false;
}

int sim_robot(const asr::server::SimRobotConfig& cfg) {
  if (!database_exists("sim-robot", cfg.db)) return 1;
  if (const auto why = port_problem(cfg.host, cfg.port)) {
    std::cerr << "asr-server sim-robot: " << *why << std::endl;
    return 1;
  }
  asr::storage::Database db(cfg.db);
  const auto s = asr::server::parse_numbers(cfg.start, "--start", 3, 5);
  asr::server::SimRobotServiceOptions o;
  o.environment = cfg.environment;
  o.start = {s[0], s[1], s[2], s.size() > 3 ? s[3] : 0.0, s.size() > 4 ? s[4] : 0.0};
  o.seed = cfg.seed;
  o.time_scale = cfg.time_scale;
  o.detector = sim_detector(cfg);
  o.motion = {cfg.base_position_noise_m, cfg.base_orientation_noise_rad, cfg.ptu_noise_rad};
  std::unique_ptr<asr::server::SimRobotService> made;
  try {
    made = std::make_unique<asr::server::SimRobotService>(db, o);
  } catch (const asr::InvalidArgument& e) {
    std::cerr << "asr-server sim-robot: " << e.what() << " (database " << db.display_name() << ")"
              << std::endl;
    return 2;
  }
  asr::server::SimRobotService& service = *made;
  asr::server::HttpServerOptions opt;
  opt.host = cfg.host;
  opt.port = static_cast<unsigned short>(cfg.port);
  opt.worker_threads = 4;
  opt.body_limit = [](const std::string&, const std::string&) { return std::size_t{1} << 20; };
  opt.error_response = [](int status, const std::string& detail) {
    return asr::server::problem(status, detail);
  };
  asr::server::HttpServer server(
      opt, [&service](const asr::server::HttpRequest& r) { return service.handle(r); });
  const unsigned short port = server.start(/*handle_signals=*/true);
  std::cout << "sim-robot: environment " << cfg.environment << ", listening on " << cfg.host << ":"
            << port << std::endl;
  server.run();
  return 0;
}

void print_report(const std::string& path, const asr::storage::ImportReport& r) {
  std::cout << path << ": " << r.kind << ": " << r.categories.size() << " categories, "
            << r.snapshots << " snapshots, " << r.observations << " observations, " << r.isms
            << " ISMs, " << r.votes << " votes, " << r.object_types.size() << " object types, "
            << r.environments.size() << " environments";
  if (!r.skipped.empty()) {
    std::cout << "; already present (skipped):";
    for (const auto& s : r.skipped) std::cout << " " << s;
  }
  std::cout << std::endl;
}

int import_files(const asr::server::ImportConfig& cfg) {
  const auto opt = asr::server::import_options(cfg);  // before the database file is created
  asr::storage::Database db(cfg.db);
  auto c = db.acquire();
  int failures = 0;
  for (const auto& f : cfg.files) {
    try {
      print_report(f, asr::storage::import_path(*c, f, opt));
    } catch (const asr::Error& e) {
      std::cerr << f << ": import failed, nothing stored: " << e.what() << std::endl;
      ++failures;
    }
  }
  return failures == 0 ? 0 : 1;
}

int seed(const asr::server::SeedConfig& cfg) {
  std::vector<asr::storage::SeedStep> steps;
  try {
    steps = asr::server::read_seed_manifest(cfg.manifest);
  } catch (const std::invalid_argument& e) {
    std::cerr << "seed: " << e.what() << std::endl;
    return 1;
  }
  asr::storage::SeedResult r;
  const std::string db = asr::storage::redact_url(cfg.db);
  try {
    r = asr::storage::seed_database(cfg.db, steps, cfg.force);
  } catch (const asr::Error& e) {
    std::cerr << "seed: failed, " << db << " is unchanged: " << e.what() << std::endl;
    return 1;
  }
  if (r.outcome == asr::storage::SeedOutcome::AlreadySeeded) {
    std::cout << "seed: " << db << " already holds " << r.categories_before
              << " scene categories; nothing imported (--force imports anyway)" << std::endl;
    return 0;
  }
  for (const auto& [path, report] : r.reports) print_report(path, report);
  std::cout << "seed: " << db << " seeded from " << cfg.manifest << std::endl;
  return 0;
}

int hash_token(const asr::server::HashTokenConfig& cfg) {
  std::cout << asr::server::to_hex(asr::server::sha256(cfg.token)) << std::endl;
  return 0;
}

int run(const asr::server::CommandConfig& command) {
  return std::visit(
      [](const auto& cfg) {
        using T = std::decay_t<decltype(cfg)>;
        if constexpr (std::is_same_v<T, asr::server::ServeConfig>) return serve(cfg);
        if constexpr (std::is_same_v<T, asr::server::ImportConfig>) return import_files(cfg);
        if constexpr (std::is_same_v<T, asr::server::SeedConfig>) return seed(cfg);
        if constexpr (std::is_same_v<T, asr::server::SimRobotConfig>) return sim_robot(cfg);
        if constexpr (std::is_same_v<T, asr::server::HealthcheckConfig>) return healthcheck(cfg);
        if constexpr (std::is_same_v<T, asr::server::HashTokenConfig>) return hash_token(cfg);
      },
      command);
}

}  // namespace

int main(int argc, char** argv) {
  // A reader of our output that went away (a pipe closed by a supervisor, `| head`) is no reason
  // to die: the write fails instead of the process.
  ::signal(SIGPIPE, SIG_IGN);
  asr::server::keep_freed_memory_for_reuse();
  const auto parsed = asr::server::parse_command_line({argv + 1, argv + argc});
  if (const auto* exit = std::get_if<asr::server::CliExit>(&parsed)) {
    (exit->code == 0 ? std::cout : std::cerr) << exit->text << std::flush;
    return exit->code;
  }
  try {
    return run(std::get<asr::server::CommandConfig>(parsed));
  } catch (const std::invalid_argument& e) {
    std::cerr << "asr-server: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "asr-server: " << e.what() << std::endl;
    return 1;
  }
}
