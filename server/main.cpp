// asr-server: parses options, wires storage, application and HTTP server, runs. The one
// top-level catch of the program lives here.
#include <iostream>
#include <thread>

#include "engine/common/error.hpp"
#include "server/app.hpp"
#include "server/config.hpp"
#include "server/http_server.hpp"
#include "server/problem.hpp"
#include "storage/database.hpp"
#include "storage/import/importers.hpp"

namespace {

int serve(const asr::server::ServeConfig& cfg) {
  asr::storage::Database db(cfg.db);
  asr::server::App app(db);
  asr::server::HttpServerOptions opt;
  opt.host = cfg.host;
  opt.port = static_cast<unsigned short>(cfg.port);
  opt.io_threads = cfg.io_threads;
  opt.worker_threads = cfg.worker_threads > 0
                           ? cfg.worker_threads
                           : std::max(4, 2 * static_cast<int>(std::thread::hardware_concurrency()));
  opt.read_timeout = std::chrono::seconds(cfg.read_timeout_s);
  opt.shutdown_grace = std::chrono::seconds(cfg.shutdown_grace_s);
  opt.body_limit = [&app](const std::string& m, const std::string& p) {
    return app.body_limit(m, p);
  };
  opt.error_response = [](int status, const std::string& detail) {
    return asr::server::problem(status, detail);
  };
  asr::server::HttpServer server(
      opt, [&app](const asr::server::HttpRequest& r) { return app.handle(r); });
  const unsigned short port = server.start();
  std::cout << "listening on " << cfg.host << ":" << port << std::endl;
  server.run(/*handle_signals=*/true);
  std::cerr << "asr-server: stopped" << std::endl;
  return 0;
}

int import_files(const asr::server::ImportConfig& cfg) {
  asr::storage::Database db(cfg.db);
  auto c = db.acquire();
  asr::storage::ImportOptions opt;
  opt.replace = cfg.replace;
  opt.environment = cfg.environment;
  int failures = 0;
  for (const auto& f : cfg.files) {
    try {
      const auto r = asr::storage::import_path(*c, f, opt);
      std::cout << f << ": " << r.kind << ": " << r.categories.size() << " categories, "
                << r.snapshots << " snapshots, " << r.observations << " observations, " << r.isms
                << " ISMs, " << r.votes << " votes, " << r.object_types.size() << " object types, "
                << r.environments.size() << " environments";
      if (!r.skipped.empty()) {
        std::cout << "; already present (skipped):";
        for (const auto& s : r.skipped) std::cout << " " << s;
      }
      std::cout << std::endl;
    } catch (const asr::Error& e) {
      std::cerr << f << ": import failed, nothing stored: " << e.what() << std::endl;
      ++failures;
    }
  }
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << asr::server::usage();
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "--version") {
    std::cout << "asr-server 0.1.0" << std::endl;
    return 0;
  }
  const std::string command = args[0];
  args.erase(args.begin());
  try {
    if (command == "serve") return serve(asr::server::parse_serve_args(args));
    if (command == "import") return import_files(asr::server::parse_import_args(args));
    std::cerr << "asr-server: unknown command '" << command << "'\n\n" << asr::server::usage();
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "asr-server: " << e.what() << "\n(see asr-server --help)" << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "asr-server: " << e.what() << std::endl;
    return 1;
  }
}
