// Background jobs (/v1/jobs): learning a model by relation-topology optimisation, queued by
// POST /v1/scene-categories/{name}/model with "trainer": "combinatorial". A job's resource,
// its progress as server-sent events, cancel and delete.
#include <chrono>

#include "engine/common/error.hpp"
#include "engine/topology/combinatorial_trainer.hpp"
#include "server/api/app.hpp"
#include "server/api/codecs_ism.hpp"
#include "server/http/problem.hpp"
#include "storage/model_store.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"

namespace asr::server {

namespace {

using storage::Transaction;

// The progress of a learning job as its resource shows it.
json write_learning_progress(const std::string& phase, const topology::Progress* p,
                             int max_evaluations, double elapsed_s) {
  json out = {{"phase", phase}, {"max_evaluations", max_evaluations}};
  if (!p) return out;
  out["evaluated"] = p->evaluated;
  out["steps"] = p->steps;
  out["best_cost"] = std::isfinite(p->best_cost) ? json(p->best_cost) : json(nullptr);
  out["current_cost"] = std::isfinite(p->current_cost) ? json(p->current_cost) : json(nullptr);
  // An upper bound: the search ends at max_evaluations, or sooner when it stops improving.
  if (p->evaluated > 0 && static_cast<int>(p->evaluated) < max_evaluations)
    out["remaining_s_at_most"] =
        elapsed_s / static_cast<double>(p->evaluated) *
        static_cast<double>(max_evaluations - static_cast<int>(p->evaluated));
  return out;
}

scene::Demonstration load_demonstration(App& app, const std::string& category,
                                        std::vector<std::string>* rotation_invariant) {
  auto c = app.db().acquire();
  Transaction tx(*c, Transaction::Kind::Read);
  storage::require_category(*c, category);
  auto demo = storage::load_category_demonstration(*c, category);
  if (rotation_invariant) *rotation_invariant = storage::rotation_invariant_types(*c);
  return demo;
}

// A learning job's work: the demonstration as it is when the job starts, the optimiser, the
// model stored in one transaction (nothing when stopped).
json run_learning(App& app, const JobContext& ctx) {
  const json request = json::parse(ctx.row.request);
  topology::CombinatorialParameters params = read_combinatorial_parameters(request);
  params.executor = &app.compute_pool();
  params.stop = ctx.stop;
  const auto t0 = std::chrono::steady_clock::now();
  const int cap = params.search.max_evaluations;
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  ctx.report(write_learning_progress("loading", nullptr, cap, 0.0));
  const scene::Demonstration demo =
      load_demonstration(app, ctx.row.category, &params.tracks.rotation_invariant_types);
  ctx.report(write_learning_progress("bounds", nullptr, cap, elapsed()));
  const auto result =
      topology::learn_tree_combinatorial(demo, params, [&](const topology::Progress& p) {
        ctx.report(write_learning_progress("search", &p, cap, elapsed()));
      });
  if (ctx.stop.stop_requested()) throw Cancelled();
  json stored = write_combinatorial_parameters(params);
  stored["outcome"] = write_combinatorial_outcome(result);
  stored["outcome"]["job"] = ctx.row.id;
  auto c = app.db().acquire();
  Transaction tx(*c);
  const auto cat = storage::require_category(*c, ctx.row.category);
  storage::save_model(*c, cat, result.tree, "learned", stored.dump());
  auto rec = storage::load_model(*c, ctx.row.category);
  tx.commit();
  json summary = write_model_summary(ctx.row.category, *rec);
  summary["tracks"] = write_track_reports(result.report);
  return summary;
}

// A job's changes as server-sent events: `job` with the resource at once and after every
// change (progress at most every 200 ms), then `end` once it has ended.
class JobEventStream : public ResponseStream {
 public:
  JobEventStream(JobManager& jobs, std::string id, std::atomic<int>& open)
      : jobs_(jobs), id_(std::move(id)), open_(open) {
    open_.fetch_add(1);
  }
  ~JobEventStream() override {
    jobs_.unwatch(id_, this);
    open_.fetch_sub(1);
  }
  JobEventStream(const JobEventStream&) = delete;
  JobEventStream& operator=(const JobEventStream&) = delete;

  std::optional<Piece> next(std::function<void()> wake) override {
    if (done_) return Piece{"", true};
    jobs_.watch(id_, this, std::move(wake));  // before reading: a change in between wakes us
    JobManager::Observation o;
    try {
      o = jobs_.observe(id_);
    } catch (const NotFound&) {  // deleted meanwhile
      done_ = true;
      return Piece{"event: end\ndata: {}\n\n", true};
    }
    if (o.version == sent_ && !o.ended) return std::nullopt;
    sent_ = o.version;
    Piece p;
    p.data =
        "id: " + std::to_string(++count_) + "\nevent: job\ndata: " + o.resource.dump() + "\n\n";
    if (o.ended) {
      done_ = true;
      p.data += "event: end\ndata: " + json{{"state", o.resource["state"]}}.dump() + "\n\n";
      p.last = true;
    }
    return p;
  }
  void closed() override { jobs_.unwatch(id_, this); }

 private:
  JobManager& jobs_;
  std::string id_;
  std::atomic<int>& open_;
  std::uint64_t sent_ = 0;
  int count_ = 0;
  bool done_ = false;
};

HttpResponse job_events(App& app, const HttpRequest& req, const std::string& id) {
  const json now = app.jobs().get(id);  // 404 first
  if (req.header("accept").find("text/event-stream") == std::string::npos)
    return json_response(200, now);
  if (app.event_streams() >= app.options().max_event_streams)
    return problem(503,
                   "the server holds its limit of " +
                       std::to_string(app.options().max_event_streams) +
                       " event streams; poll GET /v1/jobs/" + id + " or retry later",
                   "", req.path);
  return event_stream_response(
      app, std::make_shared<JobEventStream>(app.jobs(), id, app.event_stream_counter()));
}

int list_limit(const HttpRequest& req) {
  const auto* v = req.query_param("limit");
  if (!v) return 100;
  try {
    std::size_t used = 0;
    const int n = std::stoi(*v, &used);
    if (used == v->size() && n >= 1 && n <= 1000) return n;
  } catch (const std::exception&) {
  }
  throw InvalidArgument("limit", "must be an integer in 1…1000");
}

}  // namespace

json run_job(App& app, const JobContext& ctx) {
  if (ctx.row.kind == "learn_model") return run_learning(app, ctx);
  throw InvalidArgument("/kind", "unknown job kind '" + excerpt(ctx.row.kind) + "'");
}

HttpResponse queue_learning(App& app, const std::string& category, const json& body) {
  const auto params = read_combinatorial_parameters(body);  // 422 now, not in the job
  const double deadline = read_learning_deadline(body);
  {
    std::size_t observations = 0;
    for (const auto& s : load_demonstration(app, category, nullptr).snapshots)
      observations += s.size();
    if (observations == 0)
      throw Conflict("scene category '" + category +
                     "' has no demonstrations to learn from: POST snapshots to "
                     "/v1/scene-categories/" +
                     category + "/demonstrations first");
  }
  json request = write_combinatorial_parameters(params);
  request["deadline_s"] = deadline;
  json job = app.jobs().submit("learn_model", category, request);
  auto res = json_response(202, job);
  res.headers.emplace_back("Location", "/v1/jobs/" + job["id"].get<std::string>());
  return res;
}

void register_job_routes(App& app) {
  auto& r = app.router();
  r.add("GET", "/v1/jobs", [&app](const HttpRequest& req, const PathParams&) {
    return json_response(200, app.jobs().list(list_limit(req)));
  });
  r.add("GET", "/v1/jobs/{id}", [&app](const HttpRequest&, const PathParams& p) {
    return json_response(200, app.jobs().get(p.at("id")));
  });
  r.add("POST", "/v1/jobs/{id}/cancel", [&app](const HttpRequest&, const PathParams& p) {
    return json_response(200, app.jobs().cancel(p.at("id")));
  });
  r.add("DELETE", "/v1/jobs/{id}", [&app](const HttpRequest&, const PathParams& p) {
    app.jobs().remove(p.at("id"));
    return no_content();
  });
  r.add("GET", "/v1/jobs/{id}/events", [&app](const HttpRequest& req, const PathParams& p) {
    return job_events(app, req, p.at("id"));
  });
  r.route("GET", "/v1/jobs").with_query({"limit"});
  r.route("GET", "/v1/jobs/{id}/events").with_media({"application/json", "text/event-stream"});
}

}  // namespace asr::server
