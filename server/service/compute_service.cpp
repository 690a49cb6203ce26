#include "server/service/compute_service.hpp"

#include "engine/common/error.hpp"
#include "engine/scene/object_type.hpp"
#include "server/service/references.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"

namespace asr::server {

namespace {

ModelList select_models(storage::Connection& c, RecognizerCache& recognizers,
                        const std::vector<std::string>& categories) {
  storage::Transaction tx(c, storage::Transaction::Kind::Read);
  ModelList models;
  if (categories.empty()) {
    for (const auto& s : storage::list_categories(c)) {
      if (!s.has_model) continue;
      if (auto r = recognizers.get(c, s.name)) models.emplace_back(s.name, std::move(r));
    }
    return models;
  }
  for (std::size_t i = 0; i < categories.size(); ++i) {
    const auto& name = categories[i];
    require_category_reference(c, name, "/categories/" + std::to_string(i));
    auto r = recognizers.get(c, name);
    if (!r)
      throw Conflict("scene category '" + name + "' has no model: POST /v1/scene-categories/" +
                     name + "/model to learn one");
    models.emplace_back(name, std::move(r));
  }
  return models;
}

LinesByType stored_lines_of_sight(storage::Connection& c, const std::set<std::string>& types) {
  storage::Transaction tx(c, storage::Transaction::Kind::Read);
  LinesByType out;
  for (const auto& type : types) {
    const auto info = storage::get_object_type(c, type);
    out[type] = info ? info->effective_lines_of_sight() : scene::default_lines_of_sight();
  }
  return out;
}

}  // namespace

ModelList ComputeService::models(const std::vector<std::string>& categories) {
  auto c = db_.acquire();
  return select_models(*c, recognizers_, categories);
}

std::vector<std::string> ComputeService::rotation_invariant_types() {
  auto c = db_.acquire();
  return storage::rotation_invariant_types(*c);
}

LinesByType ComputeService::lines_of_sight(const std::set<std::string>& types) {
  auto c = db_.acquire();
  return stored_lines_of_sight(*c, types);
}

}  // namespace asr::server
