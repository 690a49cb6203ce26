#include "storage/environment_store.hpp"

namespace asr::storage {

namespace {
geometry::Pose read_pose(const Statement& st, int first) {
  return geometry::Pose(
      Eigen::Vector3d(st.column_double(first), st.column_double(first + 1),
                      st.column_double(first + 2)),
      Eigen::Quaterniond(st.column_double(first + 3), st.column_double(first + 4),
                         st.column_double(first + 5), st.column_double(first + 6)));
}
void bind_pose(Statement& st, int first, const geometry::Pose& p) {
  st.bind(first, p.position.x()).bind(first + 1, p.position.y()).bind(first + 2, p.position.z());
  st.bind(first + 3, p.orientation.w()).bind(first + 4, p.orientation.x());
  st.bind(first + 5, p.orientation.y()).bind(first + 6, p.orientation.z());
}
}  // namespace

bool environment_exists(Connection& c, const std::string& name) {
  auto st = c.prepare("SELECT 1 FROM environments WHERE name = ?1");
  st.bind(1, name);
  return st.step();
}

std::optional<std::int64_t> environment_version(Connection& c, const std::string& name) {
  auto st = c.prepare("SELECT id FROM environments WHERE name = ?1");
  st.bind(1, name);
  if (!st.step()) return std::nullopt;
  return st.column_int(0);
}

bool put_environment(Connection& c, const scene::Environment& env) {
  const bool created = !delete_environment(c, env.name);
  auto ins = c.prepare(
      "INSERT INTO environments(name, grid_resolution, grid_origin_x, grid_origin_y, grid_width, "
      "grid_height, grid_cells) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7) RETURNING id");
  ins.bind(1, env.name);
  if (env.occupancy) {
    const auto& g = *env.occupancy;
    ins.bind(2, g.resolution_m).bind(3, g.origin_x_m).bind(4, g.origin_y_m);
    ins.bind(5, g.width).bind(6, g.height).bind_blob(7, g.cells.data(), g.cells.size());
  } else {
    for (int i = 2; i <= 7; ++i) ins.bind_null(i);
  }
  const std::int64_t id = ins.insert_returning_id();
  auto furn = c.prepare(
      "INSERT INTO environment_furniture(environment_id, name, px, py, pz, qw, qx, qy, qz, hx, hy, "
      "hz) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
  for (const auto& f : env.furniture) {
    furn.bind(1, id).bind(2, f.name);
    bind_pose(furn, 3, f.pose);
    furn.bind(10, f.half_extents_m.x())
        .bind(11, f.half_extents_m.y())
        .bind(12, f.half_extents_m.z());
    furn.run();
  }
  auto obj = c.prepare(
      "INSERT INTO environment_objects(environment_id, type, instance_id, px, py, pz, qw, qx, qy, "
      "qz, mesh) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)");
  for (const auto& o : env.objects) {
    obj.bind(1, id).bind(2, o.type).bind(3, o.instance_id);
    bind_pose(obj, 4, o.pose);
    obj.bind(11, o.mesh);
    obj.run();
  }
  return created;
}

std::optional<scene::Environment> get_environment(Connection& c, const std::string& name) {
  auto st = c.prepare(
      "SELECT id, grid_resolution, grid_origin_x, grid_origin_y, grid_width, grid_height, "
      "grid_cells FROM environments WHERE name = ?1");
  st.bind(1, name);
  if (!st.step()) return std::nullopt;
  scene::Environment env;
  env.name = name;
  const std::int64_t id = st.column_int(0);
  if (!st.column_is_null(1)) {
    scene::OccupancyGrid g;
    g.resolution_m = st.column_double(1);
    g.origin_x_m = st.column_double(2);
    g.origin_y_m = st.column_double(3);
    g.width = static_cast<int>(st.column_int(4));
    g.height = static_cast<int>(st.column_int(5));
    auto blob = st.column_blob(6);
    g.cells.assign(blob.begin(), blob.end());
    env.occupancy = std::move(g);
  }
  auto furn = c.prepare(
      "SELECT name, px, py, pz, qw, qx, qy, qz, hx, hy, hz FROM environment_furniture "
      "WHERE environment_id = ?1 ORDER BY id");
  furn.bind(1, id);
  while (furn.step()) {
    scene::FurnitureBox f;
    f.name = furn.column_text(0);
    f.pose = read_pose(furn, 1);
    f.half_extents_m =
        Eigen::Vector3d(furn.column_double(8), furn.column_double(9), furn.column_double(10));
    env.furniture.push_back(std::move(f));
  }
  auto obj = c.prepare(
      "SELECT type, instance_id, px, py, pz, qw, qx, qy, qz, mesh FROM environment_objects "
      "WHERE environment_id = ?1 ORDER BY id");
  obj.bind(1, id);
  while (obj.step()) {
    scene::ObjectPlacement o;
    o.type = obj.column_text(0);
    o.instance_id = obj.column_text(1);
    o.pose = read_pose(obj, 2);
    o.mesh = obj.column_text(9);
    env.objects.push_back(std::move(o));
  }
  return env;
}

std::vector<std::string> environment_names(Connection& c, int limit) {
  auto st = c.prepare("SELECT name FROM environments ORDER BY name LIMIT ?1");
  st.bind(1, limit);
  std::vector<std::string> out;
  while (st.step()) out.push_back(st.column_text(0));
  return out;
}

std::vector<EnvironmentSummary> list_environments(Connection& c) {
  auto st = c.prepare(
      "SELECT e.name, e.created_at, e.grid_cells IS NOT NULL, e.grid_width, e.grid_height, "
      "e.grid_resolution, "
      "(SELECT COUNT(*) FROM environment_furniture f WHERE f.environment_id = e.id), "
      "(SELECT COUNT(*) FROM environment_objects o WHERE o.environment_id = e.id) "
      "FROM environments e ORDER BY e.name");
  std::vector<EnvironmentSummary> out;
  while (st.step()) {
    EnvironmentSummary s;
    s.name = st.column_text(0);
    s.created_at = st.column_text(1);
    s.has_occupancy_grid = st.column_int(2) != 0;
    s.grid_width = static_cast<int>(st.column_int(3));
    s.grid_height = static_cast<int>(st.column_int(4));
    s.grid_resolution = st.column_double(5);
    s.furniture = static_cast<int>(st.column_int(6));
    s.objects = static_cast<int>(st.column_int(7));
    out.push_back(std::move(s));
  }
  return out;
}

bool delete_environment(Connection& c, const std::string& name) {
  auto st = c.prepare("DELETE FROM environments WHERE name = ?1");
  st.bind(1, name).run();
  return c.changes() > 0;
}

}  // namespace asr::storage
