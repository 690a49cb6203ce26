#include "server/api/codecs.hpp"

#include <functional>
#include <optional>

#include "engine/common/error.hpp"

namespace asr::server {

scene::ObjectObservation read_observation(const json& v, const std::string& ptr) {
  reject_unknown_fields(v, {"type", "id", "pose", "confidence", "weight"}, ptr);
  scene::ObjectObservation o;
  o.type = as_string(require_field(v, "type", ptr), ptr + "/type", 200);
  if (const auto* id = optional_field(v, "id")) o.instance_id = as_string(*id, ptr + "/id", 200);
  o.pose = read_pose(require_field(v, "pose", ptr), ptr + "/pose");
  if (const auto* c = optional_field(v, "confidence"))
    o.confidence = as_number(*c, ptr + "/confidence");
  if (const auto* w = optional_field(v, "weight")) o.weight = as_number(*w, ptr + "/weight");
  scene::validate_observation(o, ptr);
  return o;
}

json write_observation(const scene::ObjectObservation& o) {
  return {{"type", o.type},
          {"id", o.instance_id},
          {"pose", write_pose(o.pose)},
          {"confidence", finite_or_null(o.confidence)},
          {"weight", finite_or_null(o.weight)}};
}

namespace {
// (i, k) if `path` is /snapshots/i/objects/k.
std::optional<std::pair<std::size_t, std::size_t>> observation_position(const JsonPath& path) {
  const auto& st = path.steps;
  const auto key_is = [](const auto& step, const char* key) {
    return std::holds_alternative<std::string>(step) && std::get<std::string>(step) == key;
  };
  if (st.size() != 4 || !key_is(st[0], "snapshots") || !key_is(st[2], "objects") ||
      !std::holds_alternative<std::size_t>(st[1]) || !std::holds_alternative<std::size_t>(st[3]))
    return std::nullopt;
  return std::pair{std::get<std::size_t>(st[1]), std::get<std::size_t>(st[3])};
}

// Observations taken out of a demonstration body while it is parsed, by snapshot and position.
class ObservationTaker {
 public:
  // The hook for parse_json_body: converts each /snapshots/i/objects/k object as soon as it
  // closes (the first bad one ends the parse) and leaves null in its place.
  bool operator()(const JsonPath& path, json& object) {
    const auto position = observation_position(path);
    if (!position) return true;
    const auto [i, k] = *position;
    check_counts(i, k);
    if (taken_.size() <= i) taken_.resize(i + 1);
    if (taken_[i].size() <= k) taken_[i].resize(k + 1);
    taken_[i][k] = read_observation(object, path.pointer());
    object = nullptr;
    return true;
  }

  // The k-th observation of snapshot i, if it was taken.
  std::optional<scene::ObjectObservation> take(std::size_t i, std::size_t k) {
    if (i >= taken_.size() || k >= taken_[i].size()) return std::nullopt;
    return std::move(taken_[i][k]);
  }

 private:
  // The array caps, checked as the elements arrive rather than after the whole body.
  void check_counts(std::size_t i, std::size_t k) {
    if (i >= kMaxSnapshots)
      throw InvalidArgument("/snapshots",
                            "must hold at most " + std::to_string(kMaxSnapshots) + " elements");
    if (k >= kMaxObjectsPerSnapshot)
      throw InvalidArgument(
          pointer_append("/snapshots", i) + "/objects",
          "must hold at most " + std::to_string(kMaxObjectsPerSnapshot) + " elements");
    if (++total_ > kMaxObservationsPerRequest)
      throw InvalidArgument("/snapshots", "more than " +
                                              std::to_string(kMaxObservationsPerRequest) +
                                              " observations in one request");
  }

  std::vector<std::vector<std::optional<scene::ObjectObservation>>> taken_;
  std::size_t total_ = 0;
};
}  // namespace

DemonstrationBody read_demonstration_body(const HttpRequest& req) {
  ObservationTaker taker;
  const json body = parse_json_body(req, std::ref(taker));
  expect_object(body, "");
  reject_unknown_fields(body, {"snapshots", "source"}, "");
  DemonstrationBody out;
  if (const auto* s = optional_field(body, "source")) out.source = as_string(*s, "/source", 200);
  const auto& arr = as_array(require_field(body, "snapshots", ""), "/snapshots", kMaxSnapshots);
  if (arr.empty()) throw InvalidArgument("/snapshots", "must hold at least one snapshot");
  out.snapshots.reserve(arr.size());
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const std::string p = pointer_append("/snapshots", i);
    reject_unknown_fields(arr[i], {"objects"}, p);
    const std::string optr = p + "/objects";
    const auto& objs = as_array(require_field(arr[i], "objects", p), optr, kMaxObjectsPerSnapshot);
    scene::Snapshot s;
    s.reserve(objs.size());
    for (std::size_t k = 0; k < objs.size(); ++k) {
      auto taken = taker.take(i, k);
      // What was not taken is not an object; read_observation names what is wrong with it.
      s.push_back(taken ? std::move(*taken) : read_observation(objs[k], pointer_append(optr, k)));
    }
    scene::validate_snapshot(s, optr);
    out.snapshots.push_back(std::move(s));
  }
  return out;
}

json write_snapshots(const std::vector<scene::Snapshot>& snaps) {
  json arr = json::array();
  for (std::size_t i = 0; i < snaps.size(); ++i) {
    json objs = json::array();
    for (const auto& o : snaps[i]) objs.push_back(write_observation(o));
    arr.push_back({{"index", i}, {"objects", std::move(objs)}});
  }
  return arr;
}

scene::ObjectTypeInfo read_object_type(const json& v, const std::string& type) {
  scene::ObjectTypeInfo info;
  info.type = type;
  return patch_object_type(v, std::move(info));
}

scene::ObjectTypeInfo patch_object_type(const json& v, scene::ObjectTypeInfo info) {
  expect_object(v, "");
  reject_unknown_fields(
      v,
      {"type", "lines_of_sight", "bounding_box", "detection_seconds", "mesh", "rotation_invariant"},
      "");
  // A field given as null goes back to its default (JSON merge patch, RFC 7396).
  const scene::ObjectTypeInfo defaults;
  auto field = [&v](const char* name) -> const json* {
    auto it = v.find(name);
    return it == v.end() ? nullptr : &*it;
  };
  if (const auto* t = field("type")) {
    if (!t->is_null() && as_string(*t, "/type", 200) != info.type) {
      throw InvalidArgument("/type", "does not match the type in the path ('" + info.type + "')");
    }
  }
  if (const auto* los = field("lines_of_sight")) {
    if (los->is_null()) {
      info.lines_of_sight.reset();
    } else {
      const auto& arr = as_array(*los, "/lines_of_sight", kMaxLinesOfSight);
      std::vector<Eigen::Vector3d> lines;
      for (std::size_t i = 0; i < arr.size(); ++i) {
        lines.push_back(read_direction(arr[i], pointer_append("/lines_of_sight", i)));
      }
      info.lines_of_sight = std::move(lines);
    }
  }
  if (const auto* box = field("bounding_box")) {
    if (box->is_null()) {
      info.bounding_box.reset();
    } else {
      const auto& arr = as_array(*box, "/bounding_box", 8);
      if (arr.size() != 8) throw InvalidArgument("/bounding_box", "must hold exactly 8 corners");
      std::array<Eigen::Vector3d, 8> c;
      for (std::size_t i = 0; i < 8; ++i)
        c[i] = read_position(arr[i], pointer_append("/bounding_box", i));
      info.bounding_box = c;
    }
  }
  if (const auto* d = field("detection_seconds")) {
    info.detection_seconds =
        d->is_null() ? defaults.detection_seconds : as_number(*d, "/detection_seconds");
  }
  if (const auto* m = field("mesh")) info.mesh = m->is_null() ? "" : as_string(*m, "/mesh", 2000);
  if (const auto* r = field("rotation_invariant")) {
    info.rotation_invariant =
        r->is_null() ? defaults.rotation_invariant : as_bool(*r, "/rotation_invariant");
  }
  scene::validate_object_type(info, "");
  return info;
}

json write_object_type(const scene::ObjectTypeInfo& info) {
  json lines = json::array();
  for (const auto& l : info.effective_lines_of_sight()) lines.push_back(write_vec3(l));
  json box = json::array();
  for (const auto& c : info.effective_bounding_box()) box.push_back(write_vec3(c));
  return {{"type", info.type},
          {"lines_of_sight", std::move(lines)},
          {"lines_of_sight_default", !info.lines_of_sight.has_value()},
          {"bounding_box", std::move(box)},
          {"bounding_box_default", !info.bounding_box.has_value()},
          {"detection_seconds", info.detection_seconds},
          {"mesh", info.mesh},
          {"rotation_invariant", info.rotation_invariant}};
}

json write_category(const storage::CategorySummary& s) {
  return {{"name", s.name},
          {"description", s.description},
          {"created_at", s.created_at},
          {"demonstration_count", s.demonstrations},
          {"snapshot_count", s.snapshots},
          {"observation_count", s.observations},
          {"has_model", s.has_model},
          {"model_source", s.has_model ? json(s.model_source) : json(nullptr)}};
}

json write_demonstration(const storage::DemonstrationSummary& s) {
  return {{"id", s.id},
          {"category", s.category},
          {"source", s.source},
          {"created_at", s.created_at},
          {"snapshot_count", s.snapshots},
          {"observation_count", s.observations}};
}

scene::Environment read_environment(const json& v, const std::string& name) {
  reject_unknown_fields(v, {"name", "occupancy_grid", "furniture", "objects"}, "");
  scene::Environment env;
  env.name = name;
  if (const auto* n = optional_field(v, "name")) {
    if (as_string(*n, "/name", 200) != name) {
      throw InvalidArgument("/name", "does not match the name in the path ('" + name + "')");
    }
  }
  if (const auto* g = optional_field(v, "occupancy_grid")) {
    const std::string p = "/occupancy_grid";
    reject_unknown_fields(*g, {"resolution", "origin", "width", "height", "cells"}, p);
    scene::OccupancyGrid grid;
    grid.resolution_m = as_number(require_field(*g, "resolution", p), p + "/resolution");
    const auto& origin = as_array(require_field(*g, "origin", p), p + "/origin", 2);
    if (origin.size() != 2) throw InvalidArgument(p + "/origin", "must be [x, y]");
    grid.origin_x_m = as_number(origin[0], p + "/origin/0");
    grid.origin_y_m = as_number(origin[1], p + "/origin/1");
    grid.width =
        static_cast<int>(as_integer(require_field(*g, "width", p), p + "/width", 1, 1 << 16));
    grid.height =
        static_cast<int>(as_integer(require_field(*g, "height", p), p + "/height", 1, 1 << 16));
    const auto& cells = as_array(require_field(*g, "cells", p), p + "/cells", scene::kMaxGridCells);
    grid.cells.resize(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const auto& c = cells[i];
      if (!c.is_number_integer() || c.get<long long>() < -1 || c.get<long long>() > 100) {
        throw InvalidArgument(pointer_append(p + "/cells", i), "must be an integer −1 or 0…100");
      }
      grid.cells[i] = static_cast<std::int8_t>(c.get<int>());
    }
    env.occupancy = std::move(grid);
  }
  if (const auto* f = optional_field(v, "furniture")) {
    const auto& arr = as_array(*f, "/furniture", kMaxEnvironmentObjects);
    for (std::size_t i = 0; i < arr.size(); ++i) {
      const std::string p = pointer_append("/furniture", i);
      reject_unknown_fields(arr[i], {"name", "pose", "half_extents"}, p);
      scene::FurnitureBox b;
      b.name = as_string(require_field(arr[i], "name", p), p + "/name", 200);
      b.pose = read_pose(require_field(arr[i], "pose", p), p + "/pose");
      b.half_extents_m = read_vec3(require_field(arr[i], "half_extents", p), p + "/half_extents");
      env.furniture.push_back(std::move(b));
    }
  }
  if (const auto* o = optional_field(v, "objects")) {
    const auto& arr = as_array(*o, "/objects", kMaxEnvironmentObjects);
    for (std::size_t i = 0; i < arr.size(); ++i) {
      const std::string p = pointer_append("/objects", i);
      reject_unknown_fields(arr[i], {"type", "id", "pose", "mesh"}, p);
      scene::ObjectPlacement pl;
      pl.type = as_string(require_field(arr[i], "type", p), p + "/type", 200);
      if (const auto* id = optional_field(arr[i], "id"))
        pl.instance_id = as_string(*id, p + "/id", 200);
      pl.pose = read_pose(require_field(arr[i], "pose", p), p + "/pose");
      if (const auto* m = optional_field(arr[i], "mesh"))
        pl.mesh = as_string(*m, p + "/mesh", 2000);
      env.objects.push_back(std::move(pl));
    }
  }
  scene::validate_environment(env);
  return env;
}

json write_environment(const scene::Environment& env, bool with_cells) {
  json out = {{"name", env.name}};
  if (env.occupancy) {
    const auto& g = *env.occupancy;
    json grid = {{"resolution", g.resolution_m},
                 {"origin", json::array({g.origin_x_m, g.origin_y_m})},
                 {"width", g.width},
                 {"height", g.height}};
    if (with_cells) {
      json cells = json::array();
      for (auto c : g.cells) cells.push_back(static_cast<int>(c));
      grid["cells"] = std::move(cells);
    }
    out["occupancy_grid"] = std::move(grid);
  } else {
    out["occupancy_grid"] = nullptr;
  }
  json furniture = json::array();
  for (const auto& f : env.furniture) {
    furniture.push_back({{"name", f.name},
                         {"pose", write_pose(f.pose)},
                         {"half_extents", write_vec3(f.half_extents_m)}});
  }
  out["furniture"] = std::move(furniture);
  json objects = json::array();
  for (const auto& o : env.objects) {
    objects.push_back(
        {{"type", o.type}, {"id", o.instance_id}, {"pose", write_pose(o.pose)}, {"mesh", o.mesh}});
  }
  out["objects"] = std::move(objects);
  return out;
}

json write_environment_summary(const storage::EnvironmentSummary& s) {
  json grid = nullptr;
  if (s.has_occupancy_grid) {
    grid = {{"width", s.grid_width}, {"height", s.grid_height}, {"resolution", s.grid_resolution}};
  }
  return {{"name", s.name},
          {"created_at", s.created_at},
          {"occupancy_grid", std::move(grid)},
          {"furniture_count", s.furniture},
          {"object_count", s.objects}};
}

json write_import_report(const storage::ImportReport& r) {
  return {{"kind", r.kind},
          {"categories", r.categories},
          {"object_types", r.object_types},
          {"environments", r.environments},
          {"skipped", r.skipped},
          {"counts",
           {{"categories", r.categories.size()},
            {"snapshots", r.snapshots},
            {"observations", r.observations},
            {"isms", r.isms},
            {"votes", r.votes},
            {"object_types", r.object_types.size()},
            {"environments", r.environments.size()}}}};
}

}  // namespace asr::server
