// Learning ISM trees (/v1/scene-categories/{name}/model) and passive scene recognition
// (/v1/recognize). Learning and recognition run on the worker pool that calls the handler;
// SQLite is held only to read the inputs and to store the result.
#include <chrono>
#include <limits>
#include <map>
#include <set>

#include "engine/common/error.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/prediction/scene_sampler.hpp"
#include "server/api/app.hpp"
#include "server/api/codecs.hpp"
#include "server/api/codecs_ism.hpp"
#include "server/http/problem.hpp"
#include "server/service/references.hpp"
#include "storage/model_store.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"

namespace asr::server {

namespace {

using storage::Transaction;

storage::ModelRecord require_model(storage::Connection& c, const std::string& category) {
  storage::require_category(c, category);
  auto rec = storage::load_model(c, category);
  if (!rec) throw NotFound("model of scene category", category);
  return std::move(*rec);
}

HttpResponse learn(App& app, const HttpRequest& req, const std::string& name) {
  json body = parse_optional_json_body(req);
  if (read_trainer(body) == Trainer::Combinatorial) return queue_learning(app, name, body);
  if (body.is_object()) body.erase("trainer");
  ism::TrainerParameters params = read_trainer_parameters(body);
  params.stop = req.stop;
  scene::Demonstration demo;
  {
    auto c = app.db().acquire();
    Transaction tx(*c, Transaction::Kind::Read);
    storage::require_category(*c, name);
    demo = storage::load_category_demonstration(*c, name);
    params.rotation_invariant_types = storage::rotation_invariant_types(*c);
  }
  std::size_t observations = 0;
  for (const auto& s : demo.snapshots) observations += s.size();
  if (observations == 0) {
    throw Conflict("scene category '" + name +
                   "' has no demonstrations to learn from: POST snapshots to "
                   "/v1/scene-categories/" +
                   name + "/demonstrations first");
  }
  std::vector<ism::TrackReport> report;
  const ism::IsmTree tree = ism::learn_tree(demo, params, &report);
  auto c = app.db().acquire();
  Transaction tx(*c);
  const auto cat = storage::require_category(*c, name);
  storage::save_model(*c, cat, tree, "learned", write_trainer_parameters(params).dump());
  const auto rec = require_model(*c, name);
  tx.commit();
  json summary = write_model_summary(name, rec);
  summary["tracks"] = write_track_reports(report);
  auto res = json_response(201, summary);
  res.headers.emplace_back("Location", req.path);
  return res;
}

// The models named in `categories` (422 unknown, 409 without a model), or every model.
ModelList select_models(App& app, const json& body) {
  std::vector<std::string> names;
  if (const auto* cats = optional_field(body, "categories")) {
    const auto& list = as_array(*cats, "/categories", kMaxCategoriesPerRequest);
    for (std::size_t i = 0; i < list.size(); ++i)
      names.push_back(as_string(list[i], pointer_append("/categories", i), 200));
    if (names.empty()) return {};
  }
  return app.compute().models(names);
}

std::vector<scene::ObjectObservation> read_objects(const json& body) {
  const auto& arr =
      as_array(require_field(body, "objects", ""), "/objects", kMaxRecognitionObjects);
  std::vector<scene::ObjectObservation> objects;
  objects.reserve(arr.size());
  for (std::size_t i = 0; i < arr.size(); ++i)
    objects.push_back(read_observation(arr[i], pointer_append("/objects", i)));
  return objects;
}

// Recognition over the models, side by side on params.executor; instances by confidence (stable
// over the model order).
std::vector<ism::SceneInstance> run_recognition(
    const ModelList& models, const std::vector<scene::ObjectObservation>& objects,
    const ism::RecognitionParameters& params, ism::RecognitionStats& stats,
    std::vector<std::string>* evaluated) {
  std::vector<const ism::Recognizer*> relevant;
  for (const auto& [name, r] : models) {
    if (objects.empty() || !r->recognizer.is_relevant(objects)) continue;
    if (evaluated) evaluated->push_back(name);
    relevant.push_back(&r->recognizer);
  }
  return ism::recognize_all(relevant, objects, params, &stats);
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

HttpResponse recognize(App& app, const HttpRequest& req) {
  const json body = parse_json_body(req);
  reject_unknown_fields(body,
                        {"objects", "categories", "rater", "bin_size", "max_projection_angle_deg",
                         "max_results_per_category", "min_confidence"},
                        "");
  const auto objects = read_objects(body);
  ism::RecognitionParameters params = read_recognition_parameters(body);
  params.rotation_invariant_types = app.compute().rotation_invariant_types();
  params.stop = req.stop;
  params.executor = &app.compute_pool();
  const ModelList models = select_models(app, body);
  const auto t0 = std::chrono::steady_clock::now();
  ism::RecognitionStats stats;
  std::vector<std::string> evaluated;
  const auto instances = run_recognition(models, objects, params, stats, &evaluated);
  const double elapsed = ms_since(t0);
  if (instances.size() > kMaxAnswerInstances)
    throw InvalidArgument("/max_results_per_category",
                          "the answer would hold " + std::to_string(instances.size()) +
                              " instances, more than the " + std::to_string(kMaxAnswerInstances) +
                              " an answer holds: set max_results_per_category (e.g. 10) or "
                              "min_confidence");
  json out_instances = json::array();
  for (const auto& inst : instances) out_instances.push_back(write_instance(inst));
  return json_response(200, {{"instances", std::move(out_instances)},
                             {"categories_evaluated", evaluated},
                             {"statistics",
                              {{"votes_cast", stats.votes_cast},
                               {"bins", stats.bins},
                               {"origins_evaluated", stats.origins_evaluated},
                               {"support_tests", stats.support_tests},
                               {"results", stats.results},
                               {"most_ism_results", stats.most_ism_results}}},
                             {"elapsed_ms", elapsed}});
}

// Lines of sight of the predicted types (object frame).
LinesByType lines_for(App& app, const std::vector<prediction::BufferedInstance>& buffer) {
  std::set<std::string> types;
  for (const auto& inst : buffer)
    for (const auto& key : inst.missing) types.insert(key.type);
  return app.compute().lines_of_sight(types);
}

prediction::PredictionParameters read_prediction_parameters(const json& body) {
  prediction::PredictionParameters pp;
  if (const auto* v = optional_field(body, "sample_size")) {
    pp.sample_size = static_cast<int>(as_integer(*v, "/sample_size", 1, kMaxSampleSize));
  }
  if (const auto* v = optional_field(body, "predictions_per_object")) {
    pp.predictions_per_object =
        static_cast<int>(as_integer(*v, "/predictions_per_object", 1, kMaxPredictionsPerObject));
  }
  if (const auto* v = optional_field(body, "seed")) {
    pp.seed = static_cast<std::uint64_t>(
        as_integer(*v, "/seed", 0, std::numeric_limits<long long>::max()));
  }
  if (const auto* v = optional_field(body, "equal_per_category"))
    pp.equal_per_category = as_bool(*v, "/equal_per_category");
  pp.validate();
  if (static_cast<long long>(pp.sample_size) * std::max(1, pp.predictions_per_object) >
      kMaxPredictionDraws)
    throw InvalidArgument("/sample_size", "sample_size × predictions_per_object must be at most " +
                                              std::to_string(kMaxPredictionDraws));
  return pp;
}

// The incomplete instances a prediction round draws from, and the models they belong to.
struct PredictionInput {
  std::vector<prediction::BufferedInstance> buffer;
  std::map<std::string, std::shared_ptr<const CompiledModel>> models;
};

// From `objects`: recognized first; complete instances predict nothing.
PredictionInput recognized_input(App& app, const json& body, std::stop_token stop) {
  PredictionInput in;
  json recognition = body;
  recognition.erase("sample_size");
  const auto objects = read_objects(body);
  ism::RecognitionParameters rp = read_recognition_parameters(recognition);
  rp.rotation_invariant_types = app.compute().rotation_invariant_types();
  rp.stop = std::move(stop);
  rp.executor = &app.compute_pool();
  const ModelList models = select_models(app, body);
  for (const auto& [name, m] : models) in.models[name] = m;
  ism::RecognitionStats stats;
  for (const auto& inst : run_recognition(models, objects, rp, stats, nullptr)) {
    if (inst.missing.empty()) continue;
    in.buffer.push_back(
        {inst.id, inst.category, inst.confidence, inst.reference_pose, inst.missing});
  }
  return in;
}

// One entry of `instances` (a scene instance as recognize answers it; pointer `p`).
prediction::BufferedInstance read_buffered_instance(const json& v, const std::string& p) {
  reject_unknown_fields(v,
                        {"id", "category", "confidence", "complete", "reference_pose", "objects",
                         "missing", "sub_instances"},
                        p);
  prediction::BufferedInstance inst;
  inst.category = as_string(require_field(v, "category", p), p + "/category", 200);
  inst.confidence = as_number(require_field(v, "confidence", p), p + "/confidence");
  if (inst.confidence < 0.0 || inst.confidence > 1.0)
    throw InvalidArgument(p + "/confidence", "must be in [0, 1]");
  inst.reference = read_pose(require_field(v, "reference_pose", p), p + "/reference_pose");
  const auto& missing = as_array(require_field(v, "missing", p), p + "/missing", 10000);
  for (std::size_t k = 0; k < missing.size(); ++k) {
    const std::string mp = pointer_append(p + "/missing", k);
    reject_unknown_fields(missing[k], {"type", "id"}, mp);
    ism::MemberKey key{as_string(require_field(missing[k], "type", mp), mp + "/type", 200), ""};
    if (const auto* id = optional_field(missing[k], "id"))
      key.instance_id = as_string(*id, mp + "/id", 200);
    inst.missing.push_back(std::move(key));
  }
  if (const auto* id = optional_field(v, "id")) {
    inst.id = as_string(*id, p + "/id", 200);
  } else {
    ism::SceneInstance tmp;
    tmp.category = inst.category;
    tmp.reference_pose = inst.reference;
    inst.id = ism::instance_value_id(tmp);
  }
  return inst;
}

// From `instances` the client recognized before: each category needs a model.
PredictionInput given_input(App& app, const json& body) {
  PredictionInput in;
  const auto& arr = as_array(body.at("instances"), "/instances", kMaxRecognitionObjects);
  auto c = app.db().acquire();
  Transaction tx(*c, Transaction::Kind::Read);
  for (std::size_t i = 0; i < arr.size(); ++i) {
    auto inst = read_buffered_instance(arr[i], pointer_append("/instances", i));
    if (!in.models.count(inst.category)) {
      require_category_reference(*c, inst.category, pointer_append("/instances", i) + "/category");
      auto m = app.recognizers().get(*c, inst.category);
      if (!m) throw Conflict("scene category '" + inst.category + "' has no model");
      in.models[inst.category] = std::move(m);
    }
    in.buffer.push_back(std::move(inst));
  }
  return in;
}

json write_prediction_round(const prediction::PredictionRound& round,
                            const std::vector<prediction::BufferedInstance>& buffer) {
  json predictions = json::array();
  for (const auto& p : round.predictions) predictions.push_back(write_prediction(p));
  json sampled = json::array();
  for (const auto& [i, n] : round.drawn) {
    sampled.push_back({{"id", buffer[i].id},
                       {"category", buffer[i].category},
                       {"confidence", buffer[i].confidence},
                       {"draws", n}});
  }
  json remaining = json::array();
  for (std::size_t i : round.remaining) {
    remaining.push_back({{"id", buffer[i].id},
                         {"category", buffer[i].category},
                         {"confidence", buffer[i].confidence}});
  }
  return {{"predictions", std::move(predictions)},
          {"sampled_instances", std::move(sampled)},
          {"remaining_instances", std::move(remaining)},
          {"compositions", round.compositions}};
}

HttpResponse predict(App& app, const HttpRequest& req) {
  const json body = parse_json_body(req);
  reject_unknown_fields(
      body,
      {"objects", "instances", "categories", "sample_size", "predictions_per_object", "seed",
       "equal_per_category", "rater", "bin_size", "max_projection_angle_deg", "min_confidence"},
      "");
  const bool has_objects = body.contains("objects");
  if (has_objects == body.contains("instances")) {
    throw InvalidArgument(
        has_objects ? "/instances" : "/objects",
        "give either objects (recognized first) or instances, not both or neither");
  }
  prediction::PredictionParameters pp = read_prediction_parameters(body);
  pp.stop = req.stop;
  const auto t0 = std::chrono::steady_clock::now();
  const PredictionInput in =
      has_objects ? recognized_input(app, body, req.stop) : given_input(app, body);
  const double recognition_ms = has_objects ? ms_since(t0) : 0.0;
  std::map<std::string, prediction::CategoryModel> models;
  for (const auto& [name, m] : in.models)
    models[name] = prediction::CategoryModel{&m->predictor, m->demonstration_length};
  const auto lines = lines_for(app, in.buffer);
  const auto t1 = std::chrono::steady_clock::now();
  const auto round = prediction::predict_round(in.buffer, models, lines, pp);
  json out = write_prediction_round(round, in.buffer);
  out["recognition_ms"] = recognition_ms;
  out["prediction_ms"] = ms_since(t1);
  out["elapsed_ms"] = ms_since(t0);
  return json_response(200, out);
}

}  // namespace

void register_ism_routes(App& app) {
  auto& r = app.router();
  r.add("POST", "/v1/scene-categories/{name}/model",
        [&app](const HttpRequest& req, const PathParams& p) {
          return learn(app, req, p.at("name"));
        });
  r.add("GET", "/v1/scene-categories/{name}/model",
        [&app](const HttpRequest&, const PathParams& p) {
          auto c = app.db().acquire();
          Transaction tx(*c, Transaction::Kind::Read);
          return json_response(200,
                               write_model_summary(p.at("name"), require_model(*c, p.at("name"))));
        });
  r.add("DELETE", "/v1/scene-categories/{name}/model",
        [&app](const HttpRequest&, const PathParams& p) {
          auto c = app.db().acquire();
          Transaction tx(*c);
          storage::require_category(*c, p.at("name"));
          if (!storage::delete_model(*c, p.at("name")))
            throw NotFound("model of scene category", p.at("name"));
          tx.commit();
          return no_content();
        });
  r.add(
      "POST", "/v1/recognize",
      [&app](const HttpRequest& req, const PathParams&) { return recognize(app, req); }, 4u << 20);
  r.add(
      "POST", "/v1/predict",
      [&app](const HttpRequest& req, const PathParams&) { return predict(app, req); }, 4u << 20);
}

}  // namespace asr::server
