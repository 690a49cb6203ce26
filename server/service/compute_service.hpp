#pragma once
// The rules every computation of the API shares (recognize, predict, next-best-view, learning
// and sessions), written once: which models a request means, which types are rotation
// invariant, and which lines of sight a type has.
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "engine/geometry/pose.hpp"
#include "server/service/recognizer_cache.hpp"
#include "storage/database.hpp"

namespace asr::server {

using ModelList = std::vector<std::pair<std::string, std::shared_ptr<const CompiledModel>>>;
using LinesByType = std::map<std::string, std::vector<Eigen::Vector3d>>;

class ComputeService {
 public:
  ComputeService(storage::Database& db, RecognizerCache& recognizers)
      : db_(db), recognizers_(recognizers) {}

  // The models of `categories`, in their order; Conflict for one without a model (NotFound for
  // an unknown one). Every category's model, by name, if `categories` is empty.
  ModelList models(const std::vector<std::string>& categories);
  std::vector<std::string> rotation_invariant_types();
  // Lines of sight of each of `types` in its object frame: its stored metadata, else the
  // defaults (scene::default_lines_of_sight).
  LinesByType lines_of_sight(const std::set<std::string>& types);

 private:
  storage::Database& db_;
  RecognizerCache& recognizers_;
};

}  // namespace asr::server
