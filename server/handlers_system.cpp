// Health, readiness, metrics and the spec.
#include "server/app.hpp"
#include "server/openapi_spec.hpp"
#include "server/problem.hpp"

namespace asr::server {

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
    r.body = app.metrics().render();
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
