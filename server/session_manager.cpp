#include "server/session_manager.hpp"

#include <chrono>
#include <random>

#include "engine/common/error.hpp"
#include "server/app.hpp"
#include "server/codecs.hpp"
#include "server/codecs_ism.hpp"
#include "storage/environment_store.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"
#include "storage/session_store.hpp"

namespace asr::server {

namespace {

using storage::Transaction;

search::SessionConfig read_config(const json& r) {
  search::SessionConfig cfg;
  if (const auto* m = optional_field(r, "mode")) {
    const std::string mode = as_string(*m, "/mode", 20);
    if (mode == "combined")
      cfg.mode = search::SearchMode::Combined;
    else if (mode == "indirect")
      cfg.mode = search::SearchMode::Indirect;
    else if (mode == "direct")
      cfg.mode = search::SearchMode::Direct;
    else
      throw InvalidArgument("/mode", "must be combined, indirect or direct");
  }
  if (const auto* l = optional_field(r, "limits")) {
    reject_unknown_fields(*l, {"max_views", "max_robot_seconds", "max_wall_seconds"}, "/limits");
    if (const auto* v = optional_field(*l, "max_views"))
      cfg.limits.max_views = static_cast<int>(as_integer(*v, "/limits/max_views", 0, 100000));
    if (const auto* v = optional_field(*l, "max_robot_seconds"))
      cfg.limits.max_robot_seconds = as_number(*v, "/limits/max_robot_seconds");
    if (const auto* v = optional_field(*l, "max_wall_seconds"))
      cfg.limits.max_wall_seconds = as_number(*v, "/limits/max_wall_seconds");
    if (cfg.limits.max_robot_seconds < 0)
      throw InvalidArgument("/limits/max_robot_seconds", "must be ≥ 0");
    if (cfg.limits.max_wall_seconds < 0)
      throw InvalidArgument("/limits/max_wall_seconds", "must be ≥ 0");
  }
  if (const auto* req = optional_field(r, "required_scenes")) {
    const auto& arr = as_array(*req, "/required_scenes", 100);
    for (std::size_t i = 0; i < arr.size(); ++i) {
      const std::string p = pointer_append("/required_scenes", i);
      reject_unknown_fields(arr[i], {"category", "categories", "min_confidence"}, p);
      search::RequiredScene g;
      if (const auto* c = optional_field(arr[i], "category"))
        g.categories.push_back(as_string(*c, p + "/category", 200));
      if (const auto* cs = optional_field(arr[i], "categories")) {
        const auto& list = as_array(*cs, p + "/categories", 1000);
        for (std::size_t k = 0; k < list.size(); ++k)
          g.categories.push_back(as_string(list[k], pointer_append(p + "/categories", k), 200));
      }
      if (g.categories.empty()) throw InvalidArgument(p, "needs a category or categories");
      if (const auto* mc = optional_field(arr[i], "min_confidence"))
        g.min_confidence = as_number(*mc, p + "/min_confidence");
      cfg.required_scenes.push_back(std::move(g));
    }
  }
  if (const auto* s = optional_field(r, "seed"))
    cfg.seed = static_cast<std::uint64_t>(as_integer(*s, "/seed", 0, 1ll << 62));
  cfg.recognition = read_recognition_parameters(r);  // "rater" (other fields are not accepted here)
  if (const auto* v = optional_field(r, "sample_size"))
    cfg.prediction.sample_size = static_cast<int>(as_integer(*v, "/sample_size", 1, 100000));
  if (const auto* v = optional_field(r, "initial_detection"))
    cfg.initial_detection = as_bool(*v, "/initial_detection");
  return cfg;
}

json write_events(const std::vector<storage::SessionEventRow>& rows) {
  json out = json::array();
  for (const auto& e : rows) {
    out.push_back({{"id", e.id},
                   {"kind", e.kind},
                   {"from_state", e.from_state},
                   {"to_state", e.to_state},
                   {"message", e.message},
                   {"created_at", e.created_at}});
  }
  return out;
}

}  // namespace

SessionManager::~SessionManager() {
  {
    std::lock_guard lock(mutex_);
    for (auto& [id, s] : live_) s->stop = true;
  }
  for (auto& t : runners_) {
    if (t.joinable()) t.join();
  }
}

std::shared_ptr<LiveSession> SessionManager::build(const std::string& id, const json& r) {
  reject_unknown_fields(r,
                        {"environment", "categories", "robot", "mode", "limits", "required_scenes",
                         "seed", "rater", "sample_size", "initial_detection"},
                        "");
  auto s = std::make_shared<LiveSession>();
  s->id = id;
  s->request = r;
  search::SessionConfig cfg = read_config(r);
  const std::string env_name = as_string(require_field(r, "environment", ""), "/environment", 200);
  const json& robot = require_field(r, "robot", "");
  reject_unknown_fields(robot, {"adapter", "start"}, "/robot");
  const std::string adapter =
      as_string(require_field(robot, "adapter", "/robot"), "/robot/adapter", 20);
  if (adapter != "sim")
    throw InvalidArgument("/robot/adapter", "only the simulated robot ('sim') is available");
  const auto start =
      read_robot_configuration(require_field(robot, "start", "/robot"), "/robot/start");

  std::map<std::string, scene::ObjectTypeInfo> types;
  std::vector<search::CategoryModel> models;
  {
    auto c = app_.db().acquire();
    Transaction tx(*c, Transaction::Kind::Read);
    auto env = storage::get_environment(*c, env_name);
    if (!env) throw NotFound("environment", env_name);
    if (env->objects.empty())
      throw InvalidArgument("/environment", "the environment has no object placements to simulate");
    s->world = env->objects;
    if (env->occupancy) {
      s->grid = std::make_unique<nbv::CostGrid>(*env->occupancy, cfg.nbv.occupancy_threshold,
                                                cfg.nbv.robot_radius_m, cfg.nbv.inflation_m);
      cfg.cost_grid = s->grid.get();
    }
    std::vector<std::string> names;
    if (const auto* cats = optional_field(r, "categories")) {
      const auto& list = as_array(*cats, "/categories", 1000);
      for (std::size_t i = 0; i < list.size(); ++i)
        names.push_back(as_string(list[i], pointer_append("/categories", i), 200));
    } else {
      for (const auto& cs : storage::list_categories(*c)) {
        if (cs.has_model) names.push_back(cs.name);
      }
    }
    if (names.empty())
      throw InvalidArgument("/categories", "no scene category with a model to search for");
    for (const auto& n : names) {
      auto m = app_.recognizers().get(*c, n);  // NotFound for an unknown category
      if (!m) throw InvalidArgument("/categories", "scene category '" + n + "' has no model");
      s->models.push_back(m);
      s->demonstrations.push_back(
          std::make_unique<scene::Demonstration>(storage::load_category_demonstration(*c, n)));
      models.push_back({n, &m->recognizer, &m->predictor, s->demonstrations.back().get()});
    }
    for (const auto& t : storage::list_object_types(*c)) types[t.type] = t;
    cfg.recognition.rotation_invariant_types = storage::rotation_invariant_types(*c);
  }
  for (const auto& g : cfg.required_scenes) {
    for (const auto& cat : g.categories) {
      bool known = false;
      for (const auto& m : models) known = known || m.name == cat;
      if (!known)
        throw InvalidArgument("/required_scenes",
                              "'" + cat + "' is not one of the session's categories");
    }
  }
  search::apply_object_types(cfg, types);
  cfg.nbv.threads = 1;  // sessions run side by side on the worker pool
  robot_adapters::SimOptions sim;
  sim.seed = cfg.seed;
  s->robot = std::make_unique<robot_adapters::SimRobot>(s->world, types, sim, start, s->grid.get());
  s->session = std::make_unique<search::AsrSession>(std::move(models), cfg, *s->robot);
  return s;
}

json SessionManager::create(const json& request) {
  expect_object(request, "");
  std::mt19937_64 rng(
      static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()) ^
      (counter_.fetch_add(1) * 0x9E3779B97F4A7C15ull));
  static const char* hex = "0123456789abcdef";
  std::string id = "s-";
  for (int i = 0; i < 12; ++i) id += hex[rng() & 15];
  auto s = build(id, request);
  {
    auto c = app_.db().acquire();
    Transaction tx(*c);
    storage::SessionRow row;
    row.id = id;
    row.request = request.dump();
    row.state = search::state_name(s->session->state());
    row.summary = "{}";
    storage::insert_session(*c, row);
    tx.commit();
  }
  std::lock_guard lock(mutex_);
  live_[id] = s;
  return summary_of(*s);
}

std::shared_ptr<LiveSession> SessionManager::load(const std::string& id) {
  {
    std::lock_guard lock(mutex_);
    auto it = live_.find(id);
    if (it != live_.end()) return it->second;
  }
  std::optional<storage::SessionRow> row;
  {
    auto c = app_.db().acquire();
    row = storage::get_session(*c, id);
  }
  if (!row) throw NotFound("session", id);
  // Rebuild and replay the recorded steps: the same seed and inputs give the same state.
  auto s = build(id, json::parse(row->request));
  for (int i = 0; i < row->steps && s->session->step(); ++i) {
  }
  s->persisted_events = s->session->events().size();
  std::lock_guard lock(mutex_);
  auto [it, inserted] = live_.emplace(id, s);
  return it->second;
}

void SessionManager::persist(LiveSession& s) {
  const auto& ev = s.session->events();
  std::vector<storage::SessionEventRow> rows;
  for (std::size_t i = s.persisted_events; i < ev.size(); ++i) {
    rows.push_back({ev[i].id, search::event_kind_name(ev[i].kind), ev[i].from_state, ev[i].to_state,
                    ev[i].message, ""});
  }
  storage::SessionRow row;
  row.id = s.id;
  row.steps = s.session->steps();
  row.state = search::state_name(s.session->state());
  if (s.session->outcome() != search::Outcome::None)
    row.outcome = search::outcome_name(s.session->outcome());
  row.reason = s.session->reason();
  row.summary = json{{"views", s.session->statistics().views},
                     {"found", s.session->world_model().found_objects().size()}}
                    .dump();
  auto c = app_.db().acquire();
  Transaction tx(*c);
  storage::update_session(*c, row, rows);
  tx.commit();
  s.persisted_events = ev.size();
}

bool SessionManager::step_once(LiveSession& s) {
  const bool more = s.session->step();
  persist(s);
  return more;
}

json SessionManager::summary_of(LiveSession& s) {
  const auto& sess = *s.session;
  json found = json::array();
  for (const auto& o : sess.world_model().found_objects()) found.push_back(write_observation(o));
  json scenes = json::object();
  for (const auto& [cat, st] : sess.scenes()) {
    json best = nullptr;
    if (st.best)
      best = {{"id", st.best->id},
              {"confidence", st.best->confidence},
              {"reference_pose", write_pose(st.best->reference_pose)}};
    scenes[cat] = {{"confidence", st.confidence},
                   {"all_found", st.all_found},
                   {"instance_complete", st.instance_complete},
                   {"best", best}};
  }
  json views = json::array();
  for (const auto& v : sess.world_model().viewports()) {
    views.push_back({{"pose", write_pose(v.view)},
                     {"searched_types", v.searched_types},
                     {"found_types", v.found_types},
                     {"robot_seconds", v.robot_seconds}});
  }
  json required = json::array();
  for (const auto& g : sess.required_scenes()) {
    required.push_back(
        {{"categories", g.group.categories},
         {"min_confidence", g.group.min_confidence},
         {"met", g.met},
         {"best", g.best_category.empty() ? json(nullptr)
                                          : json{{"category", g.best_category},
                                                 {"confidence", g.best_confidence},
                                                 {"all_found", g.best_all_found}}},
         {"confidence_short_by", std::max(0.0, g.group.min_confidence - g.best_confidence)}});
  }
  json missing = json::array();
  for (const auto& [key, n] : sess.world_model().missing())
    missing.push_back({{"type", key.type}, {"id", key.instance_id}, {"count", n}});
  const auto& st = sess.statistics();
  json compute = json::object();
  for (const auto& [k, v] : st.compute_ms) compute[k] = v;
  const bool finished = sess.outcome() != search::Outcome::None;
  return {{"id", s.id},
          {"state", search::state_name(sess.state())},
          {"outcome", finished ? json(search::outcome_name(sess.outcome())) : json(nullptr)},
          {"reason", finished && !sess.reason().empty() ? json(sess.reason()) : json(nullptr)},
          {"running", s.running.load()},
          {"steps", sess.steps()},
          {"found_objects", std::move(found)},
          {"missing_objects", std::move(missing)},
          {"required_scenes", std::move(required)},
          {"instances", std::move(scenes)},
          {"views", std::move(views)},
          {"predictions", sess.predictions()},
          {"statistics",
           {{"views", st.views},
            {"robot_seconds", st.robot_seconds},
            {"distance_m", st.distance_m},
            {"compute_ms", compute}}},
          {"request", s.request}};
}

json SessionManager::summary(const std::string& id) {
  auto s = load(id);
  std::lock_guard lock(s->mutex);
  return summary_of(*s);
}

json SessionManager::list() {
  auto c = app_.db().acquire();
  json out = json::array();
  for (const auto& row : storage::list_sessions(*c)) {
    out.push_back({{"id", row.id},
                   {"state", row.state},
                   {"outcome", row.outcome ? json(*row.outcome) : json(nullptr)},
                   {"steps", row.steps},
                   {"created_at", row.created_at},
                   {"updated_at", row.updated_at}});
  }
  return {{"sessions", std::move(out)}};
}

json SessionManager::step(const std::string& id) {
  auto s = load(id);
  if (s->running) throw Conflict("session '" + id + "' is running; cancel it or wait");
  std::lock_guard lock(s->mutex);
  if (s->session->state() == search::State::Finished)
    throw Conflict("session '" + id + "' has finished");
  step_once(*s);
  return summary_of(*s);
}

json SessionManager::run(const std::string& id) {
  auto s = load(id);
  {
    std::lock_guard lock(s->mutex);
    if (s->session->state() == search::State::Finished)
      throw Conflict("session '" + id + "' has finished");
    if (s->running.exchange(true)) return summary_of(*s);
  }
  std::lock_guard lock(mutex_);
  runners_.emplace_back([s, this] {
    while (!s->stop) {
      std::lock_guard l(s->mutex);
      try {
        if (!step_once(*s)) break;
      } catch (const std::exception& e) {
        s->session->cancel(std::string("internal_error: ") + e.what());
        persist(*s);
        break;
      }
    }
    s->running = false;
  });
  std::lock_guard l(s->mutex);
  return summary_of(*s);
}

json SessionManager::cancel(const std::string& id) {
  auto s = load(id);
  s->stop = true;
  std::lock_guard lock(s->mutex);
  s->session->cancel("cancelled");
  persist(*s);
  return summary_of(*s);
}

void SessionManager::remove(const std::string& id) {
  std::shared_ptr<LiveSession> s;
  {
    std::lock_guard lock(mutex_);
    auto it = live_.find(id);
    if (it != live_.end()) {
      s = it->second;
      live_.erase(it);
    }
  }
  if (s) {
    s->stop = true;
    std::lock_guard lock(s->mutex);  // waits for a step in progress
  }
  auto c = app_.db().acquire();
  Transaction tx(*c);
  if (!storage::delete_session(*c, id)) throw NotFound("session", id);
  tx.commit();
}

json SessionManager::events(const std::string& id, int after, int limit, int wait_ms,
                            bool* finished) {
  auto s = load(id);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(wait_ms);
  for (;;) {
    std::vector<storage::SessionEventRow> rows;
    {
      auto c = app_.db().acquire();
      rows = storage::session_events(*c, id, after, limit);
    }
    bool done = false;
    {
      std::unique_lock lock(s->mutex, std::try_to_lock);  // a step in progress means not done
      done = lock.owns_lock() && s->session->state() == search::State::Finished && !s->running;
    }
    if (finished) *finished = done;
    if (!rows.empty() || done || std::chrono::steady_clock::now() >= deadline)
      return write_events(rows);
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
}

}  // namespace asr::server
