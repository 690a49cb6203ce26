// Learning ISM trees (/v1/scene-categories/{name}/model) and passive scene recognition
// (/v1/recognize). Learning and recognition run on the worker pool that calls the handler;
// SQLite is held only to read the inputs and to store the result.
#include <chrono>

#include "engine/common/error.hpp"
#include "engine/ism/trainer.hpp"
#include "server/app.hpp"
#include "server/codecs.hpp"
#include "server/codecs_ism.hpp"
#include "server/problem.hpp"
#include "storage/model_store.hpp"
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
  const json body = parse_optional_json_body(req);
  const ism::TrainerParameters params = read_trainer_parameters(body);
  scene::Demonstration demo;
  {
    auto c = app.db().acquire();
    Transaction tx(*c, Transaction::Kind::Read);
    storage::require_category(*c, name);
    demo = storage::load_category_demonstration(*c, name);
  }
  std::size_t observations = 0;
  for (const auto& s : demo.snapshots) observations += s.size();
  if (observations == 0) {
    throw Conflict("scene category '" + name +
                   "' has no demonstrations to learn from: POST snapshots to "
                   "/v1/scene-categories/" +
                   name + "/demonstrations first");
  }
  const ism::IsmTree tree = ism::learn_tree(demo, params);
  auto c = app.db().acquire();
  Transaction tx(*c);
  const auto cat = storage::require_category(*c, name);
  storage::save_model(*c, cat, tree, "learned", write_trainer_parameters(params).dump());
  const auto rec = require_model(*c, name);
  tx.commit();
  auto res = json_response(201, write_model_summary(name, rec));
  res.headers.emplace_back("Location", req.path);
  return res;
}

HttpResponse recognize(App& app, const HttpRequest& req) {
  const json body = parse_json_body(req);
  reject_unknown_fields(body,
                        {"objects", "categories", "rater", "bin_size", "max_projection_angle_deg",
                         "max_results_per_category", "min_confidence"},
                        "");
  const auto& arr =
      as_array(require_field(body, "objects", ""), "/objects", kMaxRecognitionObjects);
  std::vector<scene::ObjectObservation> objects;
  objects.reserve(arr.size());
  for (std::size_t i = 0; i < arr.size(); ++i)
    objects.push_back(read_observation(arr[i], pointer_append("/objects", i)));
  const ism::RecognitionParameters params = read_recognition_parameters(body);

  std::vector<std::pair<std::string, std::shared_ptr<const ism::Recognizer>>> recognizers;
  {
    auto c = app.db().acquire();
    Transaction tx(*c, Transaction::Kind::Read);
    if (const auto* cats = optional_field(body, "categories")) {
      const auto& list = as_array(*cats, "/categories", kMaxCategoriesPerRequest);
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string name = as_string(list[i], pointer_append("/categories", i), 200);
        auto r = app.recognizers().get(*c, name);
        if (!r) {
          throw Conflict("scene category '" + name + "' has no model: POST /v1/scene-categories/" +
                         name + "/model to learn one");
        }
        recognizers.emplace_back(name, std::move(r));
      }
    } else {
      for (const auto& s : storage::list_categories(*c)) {
        if (!s.has_model) continue;
        if (auto r = app.recognizers().get(*c, s.name))
          recognizers.emplace_back(s.name, std::move(r));
      }
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  ism::RecognitionStats stats;
  std::vector<ism::SceneInstance> instances;
  std::vector<std::string> evaluated;
  for (const auto& [name, r] : recognizers) {
    if (objects.empty() || !r->is_relevant(objects)) continue;
    evaluated.push_back(name);
    auto found = r->recognize(objects, params, &stats);
    instances.insert(instances.end(), std::make_move_iterator(found.begin()),
                     std::make_move_iterator(found.end()));
  }
  std::stable_sort(instances.begin(), instances.end(),
                   [](const ism::SceneInstance& a, const ism::SceneInstance& b) {
                     return a.confidence > b.confidence;
                   });
  const double elapsed =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  json out_instances = json::array();
  for (const auto& inst : instances) out_instances.push_back(write_instance(inst));
  return json_response(200, {{"instances", std::move(out_instances)},
                             {"categories_evaluated", evaluated},
                             {"statistics",
                              {{"votes_cast", stats.votes_cast},
                               {"bins", stats.bins},
                               {"origins_evaluated", stats.origins_evaluated},
                               {"support_tests", stats.support_tests}}},
                             {"elapsed_ms", elapsed}});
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
}

}  // namespace asr::server
