#include "storage/scene_store.hpp"

#include "engine/common/error.hpp"

namespace asr::storage {

namespace {

constexpr const char* kCategorySelect = R"SQL(
SELECT c.name, c.description, c.created_at,
  (SELECT COUNT(*) FROM demonstrations d WHERE d.category_id = c.id),
  (SELECT COUNT(*) FROM snapshots s JOIN demonstrations d ON d.id = s.demonstration_id
     WHERE d.category_id = c.id),
  (SELECT COUNT(*) FROM observations o JOIN snapshots s ON s.id = o.snapshot_id
     JOIN demonstrations d ON d.id = s.demonstration_id WHERE d.category_id = c.id),
  (SELECT source FROM ism_models m WHERE m.category_id = c.id)
FROM scene_categories c
)SQL";

CategorySummary read_category(const Statement& st) {
  CategorySummary s;
  s.name = st.column_text(0);
  s.description = st.column_text(1);
  s.created_at = st.column_text(2);
  s.demonstrations = static_cast<int>(st.column_int(3));
  s.snapshots = static_cast<int>(st.column_int(4));
  s.observations = static_cast<int>(st.column_int(5));
  s.has_model = !st.column_is_null(6);
  s.model_source = st.column_text(6);
  return s;
}

constexpr const char* kDemoSelect = R"SQL(
SELECT d.id, c.name, d.source, d.created_at,
  (SELECT COUNT(*) FROM snapshots s WHERE s.demonstration_id = d.id),
  (SELECT COUNT(*) FROM observations o JOIN snapshots s ON s.id = o.snapshot_id
     WHERE s.demonstration_id = d.id)
FROM demonstrations d JOIN scene_categories c ON c.id = d.category_id
)SQL";

DemonstrationSummary read_demo(const Statement& st) {
  DemonstrationSummary s;
  s.id = st.column_int(0);
  s.category = st.column_text(1);
  s.source = st.column_text(2);
  s.created_at = st.column_text(3);
  s.snapshots = static_cast<int>(st.column_int(4));
  s.observations = static_cast<int>(st.column_int(5));
  return s;
}

}  // namespace

std::int64_t create_category(Connection& c, const std::string& name,
                             const std::string& description) {
  if (category_id(c, name)) throw Conflict("scene category '" + name + "' already exists");
  auto st =
      c.prepare("INSERT INTO scene_categories(name, description) VALUES (?1, ?2) RETURNING id");
  st.bind(1, name).bind(2, description);
  return st.insert_returning_id();
}

std::optional<std::int64_t> category_id(Connection& c, const std::string& name) {
  auto st = c.prepare("SELECT id FROM scene_categories WHERE name = ?1");
  st.bind(1, name);
  if (!st.step()) return std::nullopt;
  return st.column_int(0);
}

std::int64_t require_category(Connection& c, const std::string& name) {
  auto id = category_id(c, name);
  if (!id) throw NotFound("scene category", name);
  return *id;
}

std::optional<CategorySummary> get_category(Connection& c, const std::string& name) {
  auto st = c.prepare(std::string(kCategorySelect) + " WHERE c.name = ?1");
  st.bind(1, name);
  if (!st.step()) return std::nullopt;
  return read_category(st);
}

std::vector<CategorySummary> list_categories(Connection& c) {
  auto st = c.prepare(std::string(kCategorySelect) + " ORDER BY c.name");
  std::vector<CategorySummary> out;
  while (st.step()) out.push_back(read_category(st));
  return out;
}

std::vector<std::string> category_names(Connection& c, int limit) {
  auto st = c.prepare("SELECT name FROM scene_categories ORDER BY name LIMIT ?1");
  st.bind(1, limit);
  std::vector<std::string> out;
  while (st.step()) out.push_back(st.column_text(0));
  return out;
}

bool delete_category(Connection& c, const std::string& name) {
  auto st = c.prepare("DELETE FROM scene_categories WHERE name = ?1");
  st.bind(1, name).run();
  return c.changes() > 0;
}

std::int64_t add_demonstration(Connection& c, std::int64_t category_id,
                               const std::vector<scene::Snapshot>& snapshots,
                               const std::string& source) {
  auto demo =
      c.prepare("INSERT INTO demonstrations(category_id, source) VALUES (?1, ?2) RETURNING id");
  demo.bind(1, category_id).bind(2, source);
  const std::int64_t demo_id = demo.insert_returning_id();
  auto snap =
      c.prepare("INSERT INTO snapshots(demonstration_id, idx) VALUES (?1, ?2) RETURNING id");
  auto obs = c.prepare(
      "INSERT INTO observations(snapshot_id, type, instance_id, px, py, pz, qw, qx, qy, qz, "
      "confidence, weight) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
  for (std::size_t i = 0; i < snapshots.size(); ++i) {
    snap.bind(1, demo_id).bind(2, static_cast<std::int64_t>(i));
    const std::int64_t snap_id = snap.insert_returning_id();
    for (const auto& o : snapshots[i]) {
      const auto& p = o.pose.position;
      const auto& q = o.pose.orientation;
      obs.bind(1, snap_id).bind(2, o.type).bind(3, o.instance_id);
      obs.bind(4, p.x()).bind(5, p.y()).bind(6, p.z());
      obs.bind(7, q.w()).bind(8, q.x()).bind(9, q.y()).bind(10, q.z());
      obs.bind(11, o.confidence).bind(12, o.weight);
      obs.run();
    }
  }
  return demo_id;
}

std::vector<DemonstrationSummary> list_demonstrations(Connection& c, const std::string& category) {
  auto st = c.prepare(std::string(kDemoSelect) + " WHERE c.name = ?1 ORDER BY d.id");
  st.bind(1, category);
  std::vector<DemonstrationSummary> out;
  while (st.step()) out.push_back(read_demo(st));
  return out;
}

std::optional<DemonstrationSummary> get_demonstration_summary(Connection& c,
                                                              const std::string& category,
                                                              std::int64_t id) {
  auto st = c.prepare(std::string(kDemoSelect) + " WHERE c.name = ?1 AND d.id = ?2");
  st.bind(1, category).bind(2, id);
  if (!st.step()) return std::nullopt;
  return read_demo(st);
}

std::vector<scene::Snapshot> load_snapshots(Connection& c, std::int64_t demonstration_id) {
  std::vector<scene::Snapshot> out;
  {
    auto st = c.prepare("SELECT COUNT(*) FROM snapshots WHERE demonstration_id = ?1");
    st.bind(1, demonstration_id);
    st.step();
    out.resize(static_cast<std::size_t>(st.column_int(0)));
  }
  auto st = c.prepare(
      "SELECT s.idx, o.type, o.instance_id, o.px, o.py, o.pz, o.qw, o.qx, o.qy, o.qz, "
      "o.confidence, o.weight FROM snapshots s JOIN observations o ON o.snapshot_id = s.id "
      "WHERE s.demonstration_id = ?1 ORDER BY s.idx, o.id");
  st.bind(1, demonstration_id);
  while (st.step()) {
    const auto idx = static_cast<std::size_t>(st.column_int(0));
    if (idx >= out.size()) out.resize(idx + 1);
    scene::ObjectObservation o;
    o.type = st.column_text(1);
    o.instance_id = st.column_text(2);
    o.pose = geometry::Pose(
        Eigen::Vector3d(st.column_double(3), st.column_double(4), st.column_double(5)),
        Eigen::Quaterniond(st.column_double(6), st.column_double(7), st.column_double(8),
                           st.column_double(9)));
    o.confidence = st.column_double(10);
    o.weight = st.column_double(11);
    out[idx].push_back(std::move(o));
  }
  return out;
}

bool delete_demonstration(Connection& c, const std::string& category, std::int64_t id) {
  auto st = c.prepare(
      "DELETE FROM demonstrations WHERE id = ?1 AND category_id = "
      "(SELECT id FROM scene_categories WHERE name = ?2)");
  st.bind(1, id).bind(2, category).run();
  return c.changes() > 0;
}

scene::Demonstration load_category_demonstration(Connection& c, const std::string& category) {
  scene::Demonstration d;
  d.category = category;
  for (const auto& s : list_demonstrations(c, category)) {
    auto snaps = load_snapshots(c, s.id);
    d.snapshots.insert(d.snapshots.end(), std::make_move_iterator(snaps.begin()),
                       std::make_move_iterator(snaps.end()));
  }
  return d;
}

}  // namespace asr::storage
