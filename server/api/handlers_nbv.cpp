// Next-best-view estimation (/v1/next-best-view) and line-of-sight invalidation
// (/v1/next-best-view/invalidate).
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "codec/field_table.hpp"
#include "engine/common/enum_names.hpp"
#include "engine/common/error.hpp"
#include "engine/nbv/planner.hpp"
#include "server/api/app.hpp"
#include "server/api/codecs.hpp"
#include "server/api/codecs_ism.hpp"
#include "server/http/problem.hpp"
#include "storage/environment_store.hpp"
#include "storage/object_type_store.hpp"

namespace asr::server {

namespace {

using geometry::rad_to_deg;
using storage::Transaction;

constexpr std::size_t kMaxPredictions = 50000;  // per request (the spec's maxItems)

constexpr EnumNames<geometry::FrustumMode, 4> kFrustumModeNames{{{
    {geometry::FrustumMode::Intersection, "intersection"},
    {geometry::FrustumMode::Left, "left"},
    {geometry::FrustumMode::Right, "right"},
    {geometry::FrustumMode::Union, "union"},
}}};

// The fields of `parameters`, each named once (codec/field_table.hpp); the API gives angles in
// degrees, the engine holds radians.
const json_fields::FieldTable<nbv::NbvParameters>& parameter_fields() {
  static const auto table =
      json_fields::FieldTable<nbv::NbvParameters>()
          .angle(
              "fovx_deg", [](auto& p) -> auto& { return p.frustum.fovx_rad; })
          .angle(
              "fovy_deg", [](auto& p) -> auto& { return p.frustum.fovy_rad; })
          .number(
              "ncp_m", [](auto& p) -> auto& { return p.frustum.ncp_m; })
          .number(
              "fcp_m", [](auto& p) -> auto& { return p.frustum.fcp_m; })
          .choice(
              "frustum_mode", [](auto& p) -> auto& { return p.frustum_mode; }, kFrustumModeNames)
          .angle(
              "normal_angle_deg", [](auto& p) -> auto& { return p.normal_angle_rad; })
          .angle(
              "update_angle_deg", [](auto& p) -> auto& { return p.update_angle_rad; })
          .number(
              "w_utility", [](auto& p) -> auto& { return p.w_utility; })
          .number(
              "w_base", [](auto& p) -> auto& { return p.w_base; })
          .number(
              "w_pan", [](auto& p) -> auto& { return p.w_pan; })
          .number(
              "w_tilt", [](auto& p) -> auto& { return p.w_tilt; })
          .number(
              "w_rot", [](auto& p) -> auto& { return p.w_rot; })
          .number(
              "w_recog", [](auto& p) -> auto& { return p.w_recog; })
          .number(
              "sigma_m", [](auto& p) -> auto& { return p.sigma_m; })
          .number(
              "hex_radius_m", [](auto& p) -> auto& { return p.hex_radius_m; })
          .number(
              "min_hex_radius_m", [](auto& p) -> auto& { return p.min_hex_radius_m; })
          .integer(
              "orientation_samples", [](auto& p) -> auto& { return p.orientation_samples; }, 1,
              100000)
          .number(
              "rating_epsilon", [](auto& p) -> auto& { return p.rating_epsilon; })
          .integer(
              "max_iterations", [](auto& p) -> auto& { return p.max_iterations; }, 1, 100)
          .integer(
              "occupancy_threshold", [](auto& p) -> auto& { return p.occupancy_threshold; }, 0, 100)
          .number(
              "min_utility", [](auto& p) -> auto& { return p.min_utility; })
          .number(
              "deactivated_ratio_remove",
              [](auto& p) -> auto& { return p.deactivated_ratio_remove; })
          .angle(
              "pan_min_deg", [](auto& p) -> auto& { return p.robot.pan_min_rad; })
          .angle(
              "pan_max_deg", [](auto& p) -> auto& { return p.robot.pan_max_rad; })
          .angle(
              "tilt_min_deg", [](auto& p) -> auto& { return p.robot.tilt_min_rad; })
          .angle(
              "tilt_max_deg", [](auto& p) -> auto& { return p.robot.tilt_max_rad; })
          .also("detection_seconds");
  return table;
}

nbv::NbvParameters read_parameters(const json& body) {
  nbv::NbvParameters p;
  const json* v = optional_field(body, "parameters");
  if (!v) return p;
  const std::string base = "/parameters";
  parameter_fields().read(*v, base, p);
  if (const auto* f = optional_field(*v, "detection_seconds")) {
    expect_object(*f, base + "/detection_seconds");
    for (auto it = f->begin(); it != f->end(); ++it) {
      p.detection_seconds[it.key()] =
          as_number(it.value(), pointer_append(base + "/detection_seconds", it.key()));
    }
  }
  p.validate();
  return p;
}

// Predictions as /v1/predict returns them; lines of sight from the object types when absent.
std::vector<nbv::NbvPrediction> read_predictions(App& app, const json& body) {
  const auto& arr =
      as_array(require_field(body, "predictions", ""), "/predictions", kMaxPredictions);
  std::vector<ReadPrediction> read;
  read.reserve(arr.size());
  std::set<std::string> without_lines;
  for (std::size_t i = 0; i < arr.size(); ++i) {
    read.push_back(read_prediction(arr[i], pointer_append("/predictions", i)));
    if (!read.back().has_lines) without_lines.insert(read.back().prediction.type);
  }
  const LinesByType lines = app.compute().lines_of_sight(without_lines);
  std::vector<nbv::NbvPrediction> out;
  out.reserve(read.size());
  for (auto& r : read) {
    if (!r.has_lines) {
      for (const auto& l : lines.at(r.prediction.type)) {
        r.prediction.lines.push_back((r.orientation * l).normalized());
        r.prediction.active.push_back(1);
      }
    }
    out.push_back(std::move(r.prediction));
  }
  return out;
}

json write_predictions(const std::vector<nbv::NbvPrediction>& preds, const json& original) {
  json out = original;
  for (std::size_t i = 0; i < preds.size(); ++i) {
    json los = json::array();
    for (std::size_t k = 0; k < preds[i].lines.size(); ++k) {
      los.push_back(
          {{"direction", write_vec3(preds[i].lines[k])}, {"active", preds[i].active[k] != 0}});
    }
    out[i]["lines_of_sight"] = std::move(los);
  }
  return out;
}

// Detection times of the cloud's types: stored object types, overridden by the request.
void fill_detection_seconds(App& app, const std::vector<nbv::NbvPrediction>& preds,
                            nbv::NbvParameters& p) {
  auto c = app.db().acquire();
  for (const auto& pr : preds) {
    if (p.detection_seconds.count(pr.type)) continue;
    auto info = storage::get_object_type(*c, pr.type);
    p.detection_seconds[pr.type] = info ? info->detection_seconds : scene::kDefaultDetectionSeconds;
  }
}

json write_view(const nbv::NbvParameters& p, const geometry::Pose& view) {
  return {{"pose", write_pose(view)},
          {"frustum",
           {{"fovx_deg", rad_to_deg(p.frustum.fovx_rad)},
            {"fovy_deg", rad_to_deg(p.frustum.fovy_rad)},
            {"ncp_m", p.frustum.ncp_m},
            {"fcp_m", p.frustum.fcp_m}}},
          {"left_camera", write_pose(robot::left_camera_pose(p.robot, view))},
          {"right_camera", write_pose(robot::right_camera_pose(p.robot, view))}};
}

HttpResponse next_best_view(App& app, const HttpRequest& req) {
  const auto t0 = std::chrono::steady_clock::now();
  const json body = parse_json_body(req);
  reject_unknown_fields(body, {"predictions", "robot", "environment", "used_views", "parameters"},
                        "");
  nbv::NbvRequest r;
  r.stop = req.stop;
  r.parameters = read_parameters(body);
  r.predictions = read_predictions(app, body);
  if (r.predictions.empty())
    throw InvalidArgument("/predictions", "must hold at least one prediction");
  r.current = read_robot_configuration(require_field(body, "robot", ""), "/robot");
  if (const auto* uv = optional_field(body, "used_views")) {
    const auto& arr = as_array(*uv, "/used_views", 100000);
    for (std::size_t i = 0; i < arr.size(); ++i) {
      const std::string p = pointer_append("/used_views", i);
      reject_unknown_fields(arr[i], {"pose", "object_types"}, p);
      nbv::UsedView v;
      v.view = read_pose(require_field(arr[i], "pose", p), p + "/pose");
      const auto& types =
          as_array(require_field(arr[i], "object_types", p), p + "/object_types", 10000);
      for (std::size_t k = 0; k < types.size(); ++k)
        v.object_types.push_back(as_string(types[k], pointer_append(p + "/object_types", k), 200));
      r.used_views.push_back(std::move(v));
    }
  }
  fill_detection_seconds(app, r.predictions, r.parameters);
  r.executor = &app.compute_pool();
  std::shared_ptr<const scene::CostGrid> grid;
  if (const auto* env = optional_field(body, "environment")) {
    grid = app.cost_grids().get(app.db(), as_string(*env, "/environment", 200), r.parameters,
                                "/environment");
    r.cost_grid = grid.get();
  }
  const nbv::NbvResult res = nbv::plan(r);
  json out = {{"found", res.found()},
              {"reason", res.found() ? json(nullptr) : json(nbv::kNbvStatusNames.name(res.status))},
              {"iterations", res.iterations},
              {"candidates_evaluated", res.candidates_evaluated},
              {"predictions_used", res.predictions_used}};
  const bool has_view = res.iterations > 0;
  out["view"] = has_view ? write_view(r.parameters, res.view) : json(nullptr);
  out["configuration"] = has_view ? write_robot_configuration(res.configuration) : json(nullptr);
  out["object_types"] = res.object_types;
  out["utility"] = res.utility;
  out["utility_max"] = res.utility_max;
  out["rating"] = res.rating;
  out["inverse_costs"] = {{"base_translation", res.costs.base_translation},
                          {"base_rotation", res.costs.base_rotation},
                          {"ptu", res.costs.ptu},
                          {"recognition", res.costs.recognition}};
  out["elapsed_ms"] =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return json_response(200, out);
}

HttpResponse invalidate(App& app, const HttpRequest& req) {
  const json body = parse_json_body(req);
  reject_unknown_fields(body,
                        {"predictions", "view", "configuration", "object_types", "parameters"}, "");
  const nbv::NbvParameters p = read_parameters(body);
  auto preds = read_predictions(app, body);
  geometry::Pose view;
  if (const auto* v = optional_field(body, "view")) {
    view = read_pose(*v, "/view");
  } else if (const auto* c = optional_field(body, "configuration")) {
    view = robot::view_pose(p.robot, read_robot_configuration(*c, "/configuration"));
  } else {
    throw InvalidArgument("/view", "give the reached view (pose) or the robot configuration");
  }
  std::vector<std::string> types;
  const auto& arr = as_array(require_field(body, "object_types", ""), "/object_types", 10000);
  for (std::size_t k = 0; k < arr.size(); ++k)
    types.push_back(as_string(arr[k], pointer_append("/object_types", k), 200));
  const int n = nbv::invalidate(preds, view, types, p);
  return json_response(
      200, {{"deactivated", n}, {"predictions", write_predictions(preds, body.at("predictions"))}});
}

}  // namespace

void register_nbv_routes(App& app) {
  app.router().add(
      "POST", "/v1/next-best-view",
      [&app](const HttpRequest& req, const PathParams&) { return next_best_view(app, req); },
      64u << 20);
  app.router().add(
      "POST", "/v1/next-best-view/invalidate",
      [&app](const HttpRequest& req, const PathParams&) { return invalidate(app, req); },
      64u << 20);
}

}  // namespace asr::server
