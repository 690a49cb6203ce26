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

// One metric in the Prometheus text format: its help, its type and its value.
template <class T>
void metric(std::ostream& o, const char* name, const char* type, const char* help, T value) {
  o << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n"
    << name << " " << value << "\n";
}

void session_metrics(std::ostream& o, App& app) {
  std::map<std::string, int> by_outcome;
  {
    auto c = app.db().acquire();
    by_outcome = storage::count_sessions_by_outcome(*c);
  }
  const int open = by_outcome.contains("") ? by_outcome[""] : 0;
  by_outcome.erase("");
  metric(o, "asr_sessions_running", "gauge", "Sessions with a run or step in progress.",
         app.sessions().running());
  o << "# HELP asr_sessions Stored sessions by outcome (open: none yet).\n"
    << "# TYPE asr_sessions gauge\nasr_sessions{outcome=\"open\"} " << open << "\n";
  for (const auto& [outcome, n] : by_outcome)
    o << "asr_sessions{outcome=\"" << outcome << "\"} " << n << "\n";
  metric(o, "asr_event_streams_open", "gauge", "Held-open session event streams.",
         app.event_streams());
}

void http_metrics(std::ostream& o, const HttpServer::Counters& c) {
  metric(o, "asr_http_streams_dropped_total", "counter",
         "Streamed responses dropped because the client did not read them in time.",
         c.streams_dropped);
  metric(o, "asr_http_connections_open", "gauge", "Open HTTP connections.", c.connections_open);
  metric(o, "asr_http_connections_refused_total", "counter",
         "Connections answered 503 at the connection limit.", c.connections_refused);
  metric(o, "asr_http_connections_evicted_total", "counter",
         "Waiting connections closed to make room.", c.connections_evicted);
  metric(o, "asr_http_queued_requests", "gauge", "Requests waiting for a worker.", c.queued);
  metric(o, "asr_http_rejected_total", "counter",
         "Requests refused with 503 because the queue was full.", c.rejected);
  o << "# HELP asr_http_queue_seconds Time requests waited for a worker.\n"
    << "# TYPE asr_http_queue_seconds summary\nasr_http_queue_seconds_sum " << c.queue_seconds
    << "\nasr_http_queue_seconds_count " << c.dequeued << "\n";
  metric(o, "asr_http_queue_seconds_max", "gauge", "The longest wait for a worker.",
         c.queue_seconds_max);
}

// Linux /proc: resident memory, open descriptors, CPU time.
void process_metrics(std::ostream& o) {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  if (statm >> pages_total >> pages_resident)
    metric(o, "process_resident_memory_bytes", "gauge", "Resident memory.",
           pages_resident * ::sysconf(_SC_PAGESIZE));
  std::error_code ec;
  std::size_t fds = 0;
  for (auto it = std::filesystem::directory_iterator("/proc/self/fd", ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec))
    ++fds;
  metric(o, "process_open_fds", "gauge", "Open file descriptors.", fds);
  std::ifstream stat("/proc/self/stat");
  std::string line;
  if (std::getline(stat, line)) {  // fields after the command name in parentheses
    std::istringstream rest(line.substr(line.rfind(')') + 2));
    std::vector<std::string> f((std::istream_iterator<std::string>(rest)), {});
    if (f.size() > 12) {
      const double ticks = static_cast<double>(::sysconf(_SC_CLK_TCK));
      metric(o, "process_cpu_seconds_total", "counter", "User and system CPU time.",
             (std::stod(f[11]) + std::stod(f[12])) / ticks);
    }
  }
}

// Gauges of the service besides the request metrics: sessions, the database, the build and the
// process.
std::string service_metrics(App& app) {
  std::ostringstream o;
  session_metrics(o, app);
  if (app.http_counters()) http_metrics(o, app.http_counters()());
  metric(o, "asr_database_bytes", "gauge",
         "Size of the database (the SQLite files, or the PostgreSQL database).",
         app.db().size_bytes());
  o << "# HELP asr_build_info The server's version.\n# TYPE asr_build_info gauge\n"
    << "asr_build_info{version=\"0.1.0\"} 1\n";
  process_metrics(o);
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
