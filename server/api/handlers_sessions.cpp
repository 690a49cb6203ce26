// ASR sessions: /v1/sessions and their step/run/cancel/events sub-resources.
#include "engine/common/error.hpp"
#include "server/api/app.hpp"
#include "server/api/event_stream.hpp"
#include "server/api/session_codec.hpp"
#include "server/http/pagination.hpp"
#include "server/http/problem.hpp"
#include "server/http/query.hpp"

namespace asr::server {

namespace {

HttpResponse events(App& app, const HttpRequest& req, const std::string& id) {
  const bool sse = req.header("accept").find("text/event-stream") != std::string::npos;
  int after = query_int(req, "after", 0, 0, 1 << 30);
  if (sse && !req.header("last-event-id").empty()) {
    try {
      std::size_t used = 0;
      after = std::stoi(req.header("last-event-id"), &used);
      if (used != req.header("last-event-id").size() || after < 0) throw std::invalid_argument("");
    } catch (const std::exception&) {
      throw InvalidArgument("Last-Event-ID", "must be an event id (a non-negative integer)");
    }
  }
  const int limit = query_int(req, "limit", 1000, 1, 10000);
  app.sessions().require(id);
  if (!sse) {
    const auto page = app.sessions().events(id, after, limit);
    const int next = page.events.empty() ? after : page.events.back().id;
    return json_response(200, {{"events", write_session_events(page.events)},
                               {"next_after", next},
                               {"finished", page.finished}});
  }
  if (app.event_streams() >= app.options().max_event_streams)
    return problem(503,
                   "the server holds its limit of " +
                       std::to_string(app.options().max_event_streams) +
                       " event streams; poll with Accept: application/json or retry later",
                   "", req.path);
  // One held-open response: the stored events, then each new one, then `end`.
  return event_stream_response(
      app, std::make_shared<SessionEventStream>(app.sessions(), id, after,
                                                req.query_param("limit") ? limit : 0,
                                                app.event_stream_counter()));
}

// GET /v1/sessions lists the newest first unless `order=oldest`.
PageOrder session_list_order(const HttpRequest& req) {
  const auto* order = req.query_param("order");
  if (!order || *order == "newest") return PageOrder::descending;
  if (*order == "oldest") return PageOrder::ascending;
  throw HttpError(400, "order must be 'newest' (the default) or 'oldest'", "order");
}

HttpResponse robot_result(App& app, const json& body, const std::string& id) {
  app.sessions().require(id);
  reject_unknown_fields(body, {"command_id", "result"}, "");
  const std::string command = as_string(require_field(body, "command_id", ""), "/command_id", 100);
  const bool duplicate =
      app.sessions().robot_result(id, command, require_field(body, "result", ""));
  return json_response(200,
                       {{"command_id", command}, {"accepted", true}, {"duplicate", duplicate}});
}

}  // namespace

void register_session_routes(App& app) {
  auto& r = app.router();
  r.add("POST", "/v1/sessions", [&app](const HttpRequest& req, const PathParams&) {
    const json body = parse_json_body(req);
    const auto view = app.sessions().create(read_session_spec(body), body.dump());
    auto res = json_response(201, write_session(view));
    res.headers.emplace_back("Location", "/v1/sessions/" + view.id);
    return res;
  });
  r.add("GET", "/v1/sessions", [&app](const HttpRequest& req, const PathParams&) {
    const PageOrder order = session_list_order(req);
    json rows = json::array();
    for (const auto& row : app.sessions().list()) rows.push_back(write_session_row(row));
    return json_response(200, page_of(
                                  std::move(rows), req, "sessions",
                                  [](const json& s) {
                                    return s["created_at"].get<std::string>() + " " +
                                           s["id"].get<std::string>();
                                  },
                                  order));
  });
  r.add("GET", "/v1/sessions/{id}", [&app](const HttpRequest&, const PathParams& p) {
    return json_response(200, write_session(app.sessions().summary(p.at("id"))));
  });
  r.add("DELETE", "/v1/sessions/{id}", [&app](const HttpRequest&, const PathParams& p) {
    app.sessions().remove(p.at("id"));
    return no_content();
  });
  r.add("POST", "/v1/sessions/{id}/step", [&app](const HttpRequest&, const PathParams& p) {
    return json_response(200, write_session(app.sessions().step(p.at("id"))));
  });
  r.add("POST", "/v1/sessions/{id}/run", [&app](const HttpRequest&, const PathParams& p) {
    auto res = json_response(202, write_session(app.sessions().run(p.at("id"))));
    res.headers.emplace_back("Location", "/v1/sessions/" + p.at("id"));
    return res;
  });
  r.add("POST", "/v1/sessions/{id}/cancel", [&app](const HttpRequest&, const PathParams& p) {
    return json_response(200, write_session(app.sessions().cancel(p.at("id"))));
  });
  r.add("POST", "/v1/sessions/{id}/robot-results",
        [&app](const HttpRequest& req, const PathParams& p) {
          return robot_result(app, parse_json_body(req), p.at("id"));
        });
  r.add("GET", "/v1/sessions/{id}/events", [&app](const HttpRequest& req, const PathParams& p) {
    return events(app, req, p.at("id"));
  });
  r.route("GET", "/v1/sessions").with_query({"limit", "after", "order"});
  // Deleting waits for the session's step in progress, which writes to the database.
  r.route("DELETE", "/v1/sessions/{id}").precondition_outside_transaction();
  r.route("GET", "/v1/sessions/{id}/events")
      .with_query({"after", "limit"})
      .with_media({"application/json", "text/event-stream"});
}

}  // namespace asr::server
