#include "storage/object_type_store.hpp"

#include <algorithm>

namespace asr::storage {

namespace {

std::vector<double> flatten(const std::vector<Eigen::Vector3d>& v) {
  std::vector<double> out;
  out.reserve(v.size() * 3);
  for (const auto& p : v) out.insert(out.end(), {p.x(), p.y(), p.z()});
  return out;
}

std::vector<Eigen::Vector3d> unflatten(const std::vector<double>& d) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i + 2 < d.size(); i += 3) out.emplace_back(d[i], d[i + 1], d[i + 2]);
  return out;
}

constexpr const char* kColumns =
    "name, lines_of_sight, bounding_box, detection_seconds, mesh, rotation_invariant";

scene::ObjectTypeInfo read_row(const Statement& st) {
  scene::ObjectTypeInfo info;
  info.type = st.column_text(0);
  if (!st.column_is_null(1)) info.lines_of_sight = unflatten(unpack_doubles(st.column_blob(1)));
  if (!st.column_is_null(2)) {
    auto corners = unflatten(unpack_doubles(st.column_blob(2)));
    if (corners.size() == 8) {
      std::array<Eigen::Vector3d, 8> box;
      std::copy(corners.begin(), corners.end(), box.begin());
      info.bounding_box = box;
    }
  }
  info.detection_seconds = st.column_double(3);
  info.mesh = st.column_text(4);
  info.rotation_invariant = st.column_int(5) != 0;
  return info;
}

bool exists(Connection& c, const std::string& type) {
  auto st = c.prepare("SELECT 1 FROM object_types WHERE name = ?1");
  st.bind(1, type);
  return st.step();
}

}  // namespace

bool put_object_type(Connection& c, const scene::ObjectTypeInfo& info) {
  const bool created = !exists(c, info.type);
  auto st = c.prepare(
      "INSERT INTO object_types(name, lines_of_sight, bounding_box, detection_seconds, mesh, "
      "rotation_invariant) VALUES (?1, ?2, ?3, ?4, ?5, ?6) ON CONFLICT(name) DO UPDATE SET "
      "lines_of_sight = excluded.lines_of_sight, bounding_box = excluded.bounding_box, "
      "detection_seconds = excluded.detection_seconds, mesh = excluded.mesh, "
      "rotation_invariant = excluded.rotation_invariant, updated_at = ?7");
  st.bind(1, info.type);
  std::vector<unsigned char> los, box;
  if (info.lines_of_sight) {
    los = pack_doubles(flatten(*info.lines_of_sight));
    st.bind_blob(2, los.data(), los.size());
  } else {
    st.bind_null(2);
  }
  if (info.bounding_box) {
    box = pack_doubles(flatten({info.bounding_box->begin(), info.bounding_box->end()}));
    st.bind_blob(3, box.data(), box.size());
  } else {
    st.bind_null(3);
  }
  st.bind(4, info.detection_seconds).bind(5, info.mesh).bind(6, info.rotation_invariant ? 1 : 0);
  st.bind(7, utc_now_text()).run();
  return created;
}

std::optional<scene::ObjectTypeInfo> get_object_type(Connection& c, const std::string& type) {
  auto st = c.prepare(std::string("SELECT ") + kColumns + " FROM object_types WHERE name = ?1");
  st.bind(1, type);
  if (!st.step()) return std::nullopt;
  return read_row(st);
}

std::vector<scene::ObjectTypeInfo> list_object_types(Connection& c) {
  auto st = c.prepare(std::string("SELECT ") + kColumns + " FROM object_types ORDER BY name");
  std::vector<scene::ObjectTypeInfo> out;
  while (st.step()) out.push_back(read_row(st));
  return out;
}

bool delete_object_type(Connection& c, const std::string& type) {
  auto st = c.prepare("DELETE FROM object_types WHERE name = ?1");
  st.bind(1, type).run();
  return c.changes() > 0;
}

bool upsert_lines_of_sight(Connection& c, const std::string& type,
                           const std::vector<Eigen::Vector3d>& lines, bool rotation_invariant) {
  auto info = get_object_type(c, type);
  const bool created = !info;
  if (!info) {
    info = scene::ObjectTypeInfo{};
    info->type = type;
  }
  info->lines_of_sight = lines;
  info->rotation_invariant = rotation_invariant;
  put_object_type(c, *info);
  return created;
}

bool upsert_bounding_box(Connection& c, const std::string& type,
                         const std::array<Eigen::Vector3d, 8>& corners) {
  auto info = get_object_type(c, type);
  const bool created = !info;
  if (!info) {
    info = scene::ObjectTypeInfo{};
    info->type = type;
  }
  info->bounding_box = corners;
  put_object_type(c, *info);
  return created;
}

std::vector<std::string> rotation_invariant_types(Connection& c) {
  auto st = c.prepare("SELECT name FROM object_types WHERE rotation_invariant != 0 ORDER BY name");
  std::vector<std::string> out;
  while (st.step()) out.push_back(st.column_text(0));
  std::sort(out.begin(), out.end());  // byte order, whatever the collation
  return out;
}

}  // namespace asr::storage
