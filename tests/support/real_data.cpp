#include "tests/support/real_data.hpp"

#include "storage/database.hpp"
#include "storage/import/importers.hpp"
#include "storage/model_store.hpp"
#include "storage/scene_store.hpp"
#include "tests/support/temp_dir.hpp"

namespace asr::test {

const Dataset& load_dataset(const std::string& relative) {
  static std::map<std::string, Dataset> cache;
  auto it = cache.find(relative);
  if (it != cache.end()) return it->second;
  TempDir dir;
  storage::Database db(dir.file("asr.sqlite"));
  auto c = db.acquire();
  storage::import_asr_ros_database(*c, asr_ros_data(relative), {});
  Dataset d;
  for (const auto& s : storage::list_categories(*c)) {
    d.demos[s.name] = storage::load_category_demonstration(*c, s.name);
    if (auto m = storage::load_model(*c, s.name)) d.imported[s.name] = m->tree;
  }
  return cache.emplace(relative, std::move(d)).first->second;
}

scene::Snapshot without(const scene::Snapshot& s, const std::string& type) {
  scene::Snapshot out;
  for (const auto& o : s) {
    if (o.type != type) out.push_back(o);
  }
  return out;
}

}  // namespace asr::test
