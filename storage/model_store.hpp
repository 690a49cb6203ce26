#pragma once
// Learned or imported ISM trees in SQLite, vote for vote. Functions run inside the caller's
// transaction.
#include <cstdint>
#include <optional>
#include <string>

#include "engine/ism/ism_model.hpp"
#include "storage/connection.hpp"

namespace asr::storage {

struct ModelRecord {
  ism::IsmTree tree;
  std::string source;      // "imported" | "learned"
  std::string parameters;  // trainer parameters as given (informational)
  std::string created_at;
};

// Replaces any model of the category. The tree must be valid (ism::validate_tree).
void save_model(Connection& c, std::int64_t category_id, const ism::IsmTree& tree,
                const std::string& source, const std::string& parameters);
std::optional<ModelRecord> load_model(Connection& c, const std::string& category);
bool delete_model(Connection& c, const std::string& category);
// The row id of the category's current model (a new id for every save): a cache key.
std::optional<std::int64_t> model_version(Connection& c, const std::string& category);

}  // namespace asr::storage
