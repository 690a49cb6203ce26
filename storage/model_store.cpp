#include "storage/model_store.hpp"

namespace asr::storage {

namespace {
void bind_quat(Statement& st, int first, const Eigen::Quaterniond& q) {
  st.bind(first, q.w()).bind(first + 1, q.x()).bind(first + 2, q.y()).bind(first + 3, q.z());
}
Eigen::Quaterniond read_quat(const Statement& st, int first) {
  return Eigen::Quaterniond(st.column_double(first), st.column_double(first + 1),
                            st.column_double(first + 2), st.column_double(first + 3));
}
}  // namespace

void save_model(Connection& c, std::int64_t category_id, const ism::IsmTree& tree,
                const std::string& source, const std::string& parameters) {
  auto del = c.prepare("DELETE FROM ism_models WHERE category_id = ?1");
  del.bind(1, category_id).run();
  auto model = c.prepare(
      "INSERT INTO ism_models(category_id, root, source, parameters) VALUES (?1, ?2, ?3, ?4) "
      "RETURNING id");
  model.bind(1, category_id).bind(2, tree.root).bind(3, source).bind(4, parameters);
  const std::int64_t model_id = model.insert_returning_id();
  auto ins_ism = c.prepare(
      "INSERT INTO isms(model_id, name, expected_max_weight, reference_type, reference_id) "
      "VALUES (?1, ?2, ?3, ?4, ?5) RETURNING id");
  auto ins_vote = c.prepare(
      "INSERT INTO ism_votes(ism_id, type, instance_id, radius, "
      "o2r_dir_w, o2r_dir_x, o2r_dir_y, o2r_dir_z, o2r_rot_w, o2r_rot_x, o2r_rot_y, o2r_rot_z, "
      "r2o_dir_w, r2o_dir_x, r2o_dir_y, r2o_dir_z, r2o_rot_w, r2o_rot_x, r2o_rot_y, r2o_rot_z, "
      "snapshot_index) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, "
      "?15, ?16, ?17, ?18, ?19, ?20, ?21)");
  for (const auto& [name, m] : tree.isms) {
    ins_ism.bind(1, model_id).bind(2, name).bind(3, m.expected_max_weight);
    if (m.reference) {
      ins_ism.bind(4, m.reference->type).bind(5, m.reference->instance_id);
    } else {
      ins_ism.bind_null(4).bind_null(5);
    }
    const std::int64_t ism_id = ins_ism.insert_returning_id();
    for (const auto& [key, votes] : m.votes) {
      for (const auto& v : votes) {
        ins_vote.bind(1, ism_id).bind(2, key.type).bind(3, key.instance_id).bind(4, v.radius);
        bind_quat(ins_vote, 5, v.o2r_dir);
        bind_quat(ins_vote, 9, v.o2r_rot);
        bind_quat(ins_vote, 13, v.r2o_dir);
        bind_quat(ins_vote, 17, v.r2o_rot);
        ins_vote.bind(21, v.snapshot_index);
        ins_vote.run();
      }
    }
  }
}

std::optional<ModelRecord> load_model(Connection& c, const std::string& category) {
  auto st = c.prepare(
      "SELECT m.id, m.root, m.source, m.parameters, m.created_at FROM ism_models m "
      "JOIN scene_categories c ON c.id = m.category_id WHERE c.name = ?1");
  st.bind(1, category);
  if (!st.step()) return std::nullopt;
  ModelRecord rec;
  const std::int64_t model_id = st.column_int(0);
  rec.tree.root = st.column_text(1);
  rec.source = st.column_text(2);
  rec.parameters = st.column_text(3);
  rec.created_at = st.column_text(4);
  auto isms = c.prepare(
      "SELECT id, name, expected_max_weight, reference_type, reference_id FROM isms "
      "WHERE model_id = ?1 ORDER BY name");
  isms.bind(1, model_id);
  std::map<std::int64_t, std::string> names;
  while (isms.step()) {
    ism::Ism m;
    m.name = isms.column_text(1);
    m.expected_max_weight = static_cast<int>(isms.column_int(2));
    if (!isms.column_is_null(3))
      m.reference = ism::MemberKey{isms.column_text(3), isms.column_text(4)};
    names[isms.column_int(0)] = m.name;
    rec.tree.isms.emplace(m.name, std::move(m));
  }
  auto votes = c.prepare(
      "SELECT v.ism_id, v.type, v.instance_id, v.radius, "
      "o2r_dir_w, o2r_dir_x, o2r_dir_y, o2r_dir_z, o2r_rot_w, o2r_rot_x, o2r_rot_y, o2r_rot_z, "
      "r2o_dir_w, r2o_dir_x, r2o_dir_y, r2o_dir_z, r2o_rot_w, r2o_rot_x, r2o_rot_y, r2o_rot_z, "
      "snapshot_index FROM ism_votes v JOIN isms i ON i.id = v.ism_id WHERE i.model_id = ?1 "
      "ORDER BY v.id");
  votes.bind(1, model_id);
  while (votes.step()) {
    ism::Vote v;
    v.radius = votes.column_double(3);
    v.o2r_dir = read_quat(votes, 4);
    v.o2r_rot = read_quat(votes, 8);
    v.r2o_dir = read_quat(votes, 12);
    v.r2o_rot = read_quat(votes, 16);
    v.snapshot_index = static_cast<int>(votes.column_int(20));
    auto& m = rec.tree.isms[names[votes.column_int(0)]];
    m.votes[ism::MemberKey{votes.column_text(1), votes.column_text(2)}].push_back(v);
  }
  return rec;
}

bool delete_model(Connection& c, const std::string& category) {
  auto st = c.prepare(
      "DELETE FROM ism_models WHERE category_id = (SELECT id FROM scene_categories WHERE name = "
      "?1)");
  st.bind(1, category).run();
  return c.changes() > 0;
}

std::optional<std::int64_t> model_version(Connection& c, const std::string& category) {
  auto st = c.prepare(
      "SELECT m.id FROM ism_models m JOIN scene_categories c ON c.id = m.category_id WHERE c.name "
      "= ?1");
  st.bind(1, category);
  if (!st.step()) return std::nullopt;
  return st.column_int(0);
}

}  // namespace asr::storage
