// Health, readiness, metrics and the spec.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <vector>

#include "server/api/app.hpp"
#include "server/api/openapi_spec.hpp"
#include "server/http/problem.hpp"
#include "storage/session_store.hpp"

namespace asr::server {

namespace {

// Gauges of the service besides the request metrics: sessions, the database, the build and the
// process (Linux /proc).
std::string service_metrics(App& app) {
  std::ostringstream o;
  std::map<std::string, int> by_outcome;
  {
    auto c = app.db().acquire();
    by_outcome = storage::count_sessions_by_outcome(*c);
  }
  const int open = by_outcome.contains("") ? by_outcome[""] : 0;
  by_outcome.erase("");
  o << "# HELP asr_sessions_running Sessions with a run or step in progress.\n"
    << "# TYPE asr_sessions_running gauge\nasr_sessions_running " << app.sessions().running()
    << "\n# HELP asr_sessions Stored sessions by outcome (open: none yet).\n"
    << "# TYPE asr_sessions gauge\nasr_sessions{outcome=\"open\"} " << open << "\n";
  for (const auto& [outcome, n] : by_outcome)
    o << "asr_sessions{outcome=\"" << outcome << "\"} " << n << "\n";
  std::error_code ec;
  std::uintmax_t bytes = 0;
  for (const char* suffix : {"", "-wal", "-shm"}) {
    const auto size = std::filesystem::file_size(app.db().path() + suffix, ec);
    if (!ec) bytes += size;
  }
  o << "# HELP asr_event_streams_open Held-open session event streams.\n"
    << "# TYPE asr_event_streams_open gauge\nasr_event_streams_open " << app.event_streams()
    << "\n";
  if (app.http_counters()) {
    const auto c = app.http_counters()();
    o << "# HELP asr_http_streams_dropped_total Streamed responses dropped because the client did "
         "not read them in time.\n"
      << "# TYPE asr_http_streams_dropped_total counter\nasr_http_streams_dropped_total "
      << c.streams_dropped << "\n"
      << "# HELP asr_http_connections_open Open HTTP connections.\n"
      << "# TYPE asr_http_connections_open gauge\nasr_http_connections_open " << c.connections_open
      << "\n# HELP asr_http_connections_refused_total Connections answered 503 at the connection "
         "limit.\n"
      << "# TYPE asr_http_connections_refused_total counter\nasr_http_connections_refused_total "
      << c.connections_refused
      << "\n# HELP asr_http_connections_evicted_total Waiting connections closed to make room.\n"
      << "# TYPE asr_http_connections_evicted_total counter\nasr_http_connections_evicted_total "
      << c.connections_evicted << "\n"
      << "# HELP asr_http_queued_requests Requests waiting for a worker.\n"
      << "# TYPE asr_http_queued_requests gauge\nasr_http_queued_requests " << c.queued << "\n"
      << "# HELP asr_http_rejected_total Requests refused with 503 because the queue was full.\n"
      << "# TYPE asr_http_rejected_total counter\nasr_http_rejected_total " << c.rejected << "\n"
      << "# HELP asr_http_queue_seconds Time requests waited for a worker.\n"
      << "# TYPE asr_http_queue_seconds summary\nasr_http_queue_seconds_sum " << c.queue_seconds
      << "\nasr_http_queue_seconds_count " << c.dequeued << "\n"
      << "# HELP asr_http_queue_seconds_max The longest wait for a worker.\n"
      << "# TYPE asr_http_queue_seconds_max gauge\nasr_http_queue_seconds_max "
      << c.queue_seconds_max << "\n";
  }
  o << "# HELP asr_database_bytes Size of the SQLite database files.\n"
    << "# TYPE asr_database_bytes gauge\nasr_database_bytes " << bytes << "\n"
    << "# HELP asr_build_info The server's version.\n# TYPE asr_build_info gauge\n"
    << "asr_build_info{version=\"0.1.0\"} 1\n";
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  if (statm >> pages_total >> pages_resident) {
    o << "# HELP process_resident_memory_bytes Resident memory.\n"
      << "# TYPE process_resident_memory_bytes gauge\nprocess_resident_memory_bytes "
      << pages_resident * ::sysconf(_SC_PAGESIZE) << "\n";
  }
  std::size_t fds = 0;
  for (auto it = std::filesystem::directory_iterator("/proc/self/fd", ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec))
    ++fds;
  o << "# HELP process_open_fds Open file descriptors.\n# TYPE process_open_fds gauge\n"
    << "process_open_fds " << fds << "\n";
  std::ifstream stat("/proc/self/stat");
  std::string line;
  if (std::getline(stat, line)) {  // fields after the command name in parentheses
    std::istringstream rest(line.substr(line.rfind(')') + 2));
    std::vector<std::string> f((std::istream_iterator<std::string>(rest)), {});
    if (f.size() > 12) {
      const double ticks = static_cast<double>(::sysconf(_SC_CLK_TCK));
      o << "# HELP process_cpu_seconds_total User and system CPU time.\n"
        << "# TYPE process_cpu_seconds_total counter\nprocess_cpu_seconds_total "
        << (std::stod(f[11]) + std::stod(f[12])) / ticks << "\n";
    }
  }
  return o.str();
}

}  // namespace

void register_system_routes(App& app) {
  app.router().add("GET", "/livez", [](const HttpRequest&, const PathParams&) {
    return json_response(200, {{"status", "ok"}});
  });
  app.router().add("GET", "/readyz", [&app](const HttpRequest&, const PathParams&) {
    if (app.draining()) return problem(503, "the server is shutting down", "", "/readyz");
    // Ready = the database answers.
    auto c = app.db().acquire();
    c->exec("SELECT 1");
    return json_response(200, {{"status", "ready"}});
  });
  app.router().add("GET", "/metrics", [&app](const HttpRequest&, const PathParams&) {
    HttpResponse r;
    r.content_type = "text/plain; version=0.0.4; charset=utf-8";
    r.body = app.metrics().render() + service_metrics(app);
    return r;
  });
  app.router().add("GET", "/v1/openapi.yaml", [](const HttpRequest&, const PathParams&) {
    HttpResponse r;
    r.content_type = "application/yaml";
    r.body = std::string(openapi_yaml());
    return r;
  });
  // Beside it, so that its relative references ('./robot-protocol.yaml#…') resolve.
  app.router().add("GET", "/v1/robot-protocol.yaml", [](const HttpRequest&, const PathParams&) {
    HttpResponse r;
    r.content_type = "application/yaml";
    r.body = std::string(robot_protocol_yaml());
    return r;
  });
  app.router().route("GET", "/metrics").with_media({"text/plain"});
  app.router().route("GET", "/v1/openapi.yaml").with_media({"application/yaml"});
  app.router().route("GET", "/v1/robot-protocol.yaml").with_media({"application/yaml"});
}

}  // namespace asr::server
