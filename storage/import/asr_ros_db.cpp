// Import of asr-ros ISM databases (ALGORITHMS.md §1.6): recordings become scene categories
// with one demonstration each; models become stored ISM trees, vote for vote.
#include <algorithm>
#include <map>
#include <memory>
#include <set>

#include "engine/common/error.hpp"
#include "engine/geometry/pose.hpp"
#include "engine/ism/ism_model.hpp"
#include "engine/scene/observation.hpp"
#include "storage/import/importers.hpp"
#include "storage/model_store.hpp"
#include "storage/scene_store.hpp"
#include "storage/sqlite.hpp"

namespace asr::storage {

namespace {

bool has_column(const std::vector<std::string>& cols, const std::string& name) {
  for (const auto& c : cols) {
    if (c.size() == name.size() && std::equal(c.begin(), c.end(), name.begin(), [](char a, char b) {
          return std::tolower(a) == std::tolower(b);
        })) {
      return true;
    }
  }
  return false;
}

Eigen::Quaterniond read_quaternion(const Statement& st, int first, const std::string& where) {
  auto q =
      geometry::normalized_quaternion(st.column_double(first), st.column_double(first + 1),
                                      st.column_double(first + 2), st.column_double(first + 3));
  if (!q) throw InvalidArgument("/", "zero or non-finite quaternion in " + where);
  return *q;
}

struct Recording {
  std::string name;
  std::vector<scene::Snapshot> snapshots;
};

// Checks the stop token every few thousand rows.
class RowPacer {
 public:
  explicit RowPacer(const std::stop_token& stop) : stop_(stop) {}
  void operator()() {
    if ((++rows_ & 4095u) == 0) stop_if_requested(stop_);
  }

 private:
  const std::stop_token& stop_;
  std::size_t rows_ = 0;
};

std::vector<Recording> read_recordings(SqliteConnection& src, bool legacy, RowPacer& pace) {
  std::vector<Recording> out;
  std::map<std::int64_t, std::size_t> pattern_index;
  {
    auto st = src.prepare("SELECT id, name FROM recorded_patterns ORDER BY id");
    while (st.step()) {
      pace();
      pattern_index[st.column_int(0)] = out.size();
      out.push_back(Recording{st.column_text(1), {}});
    }
  }
  // Snapshot order = ascending set id within the pattern.
  std::map<std::int64_t, std::pair<std::size_t, std::size_t>> set_slot;  // set -> (rec, idx)
  {
    auto st = src.prepare("SELECT id, patternId FROM recorded_sets ORDER BY patternId, id");
    while (st.step()) {
      pace();
      auto it = pattern_index.find(st.column_int(1));
      if (it == pattern_index.end()) continue;  // a set of no known pattern: ignored
      auto& rec = out[it->second];
      set_slot[st.column_int(0)] = {it->second, rec.snapshots.size()};
      rec.snapshots.emplace_back();
    }
  }
  const std::string sql =
      legacy ? "SELECT setId, type, observedId, px, py, pz, qw, qx, qy, qz, id "
               "FROM recorded_objects ORDER BY setId, id"
             : "SELECT p.setId, o.type, o.observedId, p.px, p.py, p.pz, p.qw, p.qx, p.qy, p.qz, "
               "p.id FROM recorded_poses p JOIN recorded_objects o ON o.id = p.objectId "
               "ORDER BY p.setId, p.id";
  auto st = src.prepare(sql);
  std::map<std::pair<std::size_t, std::size_t>, std::set<std::pair<std::string, std::string>>> keys;
  while (st.step()) {
    pace();
    auto it = set_slot.find(st.column_int(0));
    if (it == set_slot.end()) continue;
    const std::string where = "observation " + std::to_string(st.column_int(10));
    scene::ObjectObservation o;
    o.type = st.column_text(1);
    o.instance_id = st.column_text(2);
    const Eigen::Vector3d p(st.column_double(3), st.column_double(4), st.column_double(5));
    if (!p.allFinite()) throw InvalidArgument("/", "non-finite position in " + where);
    o.pose = geometry::Pose(p, read_quaternion(st, 6, where));
    scene::validate_observation(o, "/" + where);  // its messages quote no values
    // Decision (ALGORITHMS.md §1.2): duplicates of one key in a snapshot are rejected.
    if (!keys[it->second].emplace(o.type, o.instance_id).second) {
      throw InvalidArgument("/", "duplicate object (type " + excerpt(o.type) + ", id " +
                                     excerpt(o.instance_id) + ") in recorded set " +
                                     std::to_string(st.column_int(0)));
    }
    out[it->second.first].snapshots[it->second.second].push_back(std::move(o));
  }
  return out;
}

// All ISM trees of the database, keyed by root name.
std::map<std::string, ism::IsmTree> read_models(SqliteConnection& src, RowPacer& pace) {
  if (!src.table_exists("model_patterns") || !src.table_exists("model_votes") ||
      !src.table_exists("model_objects")) {
    return {};
  }
  std::map<std::int64_t, ism::Ism> by_id;
  {
    auto st = src.prepare("SELECT id, name, expectedMaxWeight FROM model_patterns ORDER BY id");
    while (st.step()) {
      pace();
      ism::Ism m;
      m.name = st.column_text(1);
      m.expected_max_weight = static_cast<int>(st.column_int(2));
      by_id[st.column_int(0)] = std::move(m);
    }
  }
  if (by_id.empty()) return {};
  std::map<std::int64_t, std::string> object_types;
  {
    auto st = src.prepare("SELECT id, type FROM model_objects");
    while (st.step()) {
      pace();
      object_types[st.column_int(0)] = st.column_text(1);
    }
  }
  {
    auto st = src.prepare(
        "SELECT id, objectId, patternId, observedId, radius, qw, qx, qy, qz, qw2, qx2, qy2, qz2, "
        "qpw, qpx, qpy, qpz, qpw2, qpx2, qpy2, qpz2, trackIndex FROM model_votes ORDER BY id");
    while (st.step()) {
      pace();
      const std::string where = "model vote " + std::to_string(st.column_int(0));
      auto pit = by_id.find(st.column_int(2));
      auto oit = object_types.find(st.column_int(1));
      if (pit == by_id.end() || oit == object_types.end()) {
        throw InvalidArgument("/", where + " refers to an unknown pattern or object");
      }
      ism::Vote v;
      v.radius = st.column_double(4);
      v.o2r_dir = read_quaternion(st, 5, where);
      v.o2r_rot = read_quaternion(st, 9, where);
      v.r2o_dir = read_quaternion(st, 13, where);
      v.r2o_rot = read_quaternion(st, 17, where);
      v.snapshot_index = static_cast<int>(st.column_int(21));
      pit->second.votes[ism::MemberKey{oit->second, st.column_text(3)}].push_back(v);
    }
  }
  std::map<std::string, ism::Ism> by_name;
  for (auto& [id, m] : by_id) {
    m.reference = ism::find_self_voting_member(m);
    std::string name = m.name;
    if (!by_name.emplace(name, std::move(m)).second) {
      throw InvalidArgument("/", "two model patterns named " + excerpt(name));
    }
  }
  // Parent relation: P is the parent of C iff P has a member of type C.
  std::map<std::string, std::string> parent;
  for (const auto& [name, m] : by_name) {
    for (const auto& [key, votes] : m.votes) {
      if (by_name.count(key.type) && key.type != name) parent.emplace(key.type, name);
    }
  }
  std::map<std::string, ism::IsmTree> trees;
  for (const auto& [name, m] : by_name) {
    if (parent.count(name)) continue;
    ism::IsmTree t;
    t.root = name;
    trees.emplace(name, std::move(t));
  }
  // Assign each ISM to the tree of its topmost ancestor (bounded walk: cycles are rejected).
  for (const auto& [name, m] : by_name) {
    std::string top = name;
    for (std::size_t steps = 0; parent.count(top); ++steps) {
      if (steps > by_name.size()) throw InvalidArgument("/", "cyclic ISM tree at " + excerpt(name));
      top = parent.at(top);
    }
    auto it = trees.find(top);
    if (it == trees.end()) throw InvalidArgument("/", "ISM " + excerpt(name) + " has no root");
    it->second.isms.emplace(name, m);
  }
  for (auto& [root, t] : trees) {
    try {
      ism::validate_tree(t);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("/", "model " + excerpt(root) +
                                     " is not a valid ISM tree: " + excerpt(e.what(), 200) + " (" +
                                     excerpt(e.pointer(), 200) + ")");
    }
  }
  return trees;
}

}  // namespace

namespace {
// SQLite's own text (which may quote the file's contents) stays out of answers; its result code
// says enough.
std::string what_sqlite_said(const StorageError& e) {
  const int code = e.sqlite_code() & 0xff;
  if (code == 18) return "a value is longer than " + std::to_string(kUntrustedMaxLength) + " bytes";
  if (code == 26) return "not a database";
  if (code == 11) return "the file is damaged or truncated";
  return "SQLite result code " + std::to_string(code);
}
}  // namespace

ImportReport import_asr_ros_database(Connection& target, const std::string& source_path,
                                     const ImportOptions& options) {
  std::unique_ptr<SqliteConnection> src;
  try {
    src = std::make_unique<SqliteConnection>(source_path, SqliteConnection::Mode::Immutable);
    src->harden_for_untrusted_file(options.stop);
    src->exec("SELECT COUNT(*) FROM sqlite_master");
  } catch (const StorageError& e) {
    stop_if_requested(options.stop);
    throw InvalidArgument("/", "not a readable SQLite database (" + what_sqlite_said(e) + ")");
  }
  if (!src->table_exists("recorded_patterns") || !src->table_exists("recorded_sets") ||
      !src->table_exists("recorded_objects")) {
    throw InvalidArgument("/",
                          "not an asr-ros ISM database (no recorded_patterns, "
                          "recorded_sets and recorded_objects tables)");
  }
  const bool current = src->table_exists("recorded_poses");
  const bool legacy = !current && has_column(src->column_names("recorded_objects"), "setId");
  if (!current && !legacy) {
    throw InvalidArgument("/",
                          "unknown asr-ros schema: neither recorded_poses nor "
                          "recorded_objects.setId");
  }
  std::vector<Recording> recordings;
  std::map<std::string, ism::IsmTree> trees;
  try {
    RowPacer pace(options.stop);
    recordings = read_recordings(*src, legacy, pace);
    trees = read_models(*src, pace);
  } catch (const StorageError& e) {
    stop_if_requested(options.stop);  // interrupted by the progress handler: the import stopped
    throw InvalidArgument("/", "unreadable asr-ros database (" + what_sqlite_said(e) + ")");
  }
  for (auto& r : recordings) {
    for (auto& snapshot : r.snapshots) {
      for (auto& o : snapshot) o.pose.position += options.offset;
    }
  }

  ImportReport report;
  report.kind = "asr_ros_database";
  std::set<std::string> names;
  for (const auto& r : recordings) names.insert(r.name);
  for (const auto& [root, t] : trees) names.insert(root);
  for (const auto& n : names) {
    try {
      scene::validate_category_name(n, "/");
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("/", "scene category " + excerpt(n) + ": " + e.what());
    }
  }
  if (names.size() > kMaxCategoriesPerImport) {
    throw InvalidArgument("/", "the database holds " + std::to_string(names.size()) +
                                   " scene categories; one import may hold at most " +
                                   std::to_string(kMaxCategoriesPerImport));
  }

  Transaction tx(target);
  const std::string source = "asr-ros import";
  for (const auto& name : names) {
    stop_if_requested(options.stop);
    if (category_id(target, name)) {
      if (!options.replace) {
        report.skipped.push_back(name);
        continue;
      }
      delete_category(target, name);
    }
    const std::int64_t cat = create_category(target, name, "");
    report.categories.push_back(name);
    for (const auto& r : recordings) {
      if (r.name != name) continue;
      add_demonstration(target, cat, r.snapshots, source);
      report.snapshots += static_cast<int>(r.snapshots.size());
      for (const auto& s : r.snapshots) report.observations += static_cast<int>(s.size());
    }
    auto t = trees.find(name);
    if (t != trees.end()) {
      save_model(target, cat, t->second, "imported", "");
      report.isms += static_cast<int>(t->second.isms.size());
      report.votes += static_cast<int>(t->second.vote_count());
    }
  }
  tx.commit();
  return report;
}

}  // namespace asr::storage
