#pragma once
// Scene categories and their demonstrations in SQLite. Functions run inside the caller's
// transaction; names are validated by the caller (engine/scene/observation.hpp).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/scene/observation.hpp"
#include "storage/connection.hpp"

namespace asr::storage {

struct CategorySummary {
  std::string name;
  std::string description;
  std::string created_at;
  int demonstrations = 0;
  int snapshots = 0;
  int observations = 0;
  bool has_model = false;
  std::string model_source;  // "imported" | "learned" | ""
};

struct DemonstrationSummary {
  std::int64_t id = 0;
  std::string category;
  std::string source;
  std::string created_at;
  int snapshots = 0;
  int observations = 0;
};

// Throws Conflict if the name exists. Returns the new row id.
std::int64_t create_category(Connection& c, const std::string& name,
                             const std::string& description);
std::optional<std::int64_t> category_id(Connection& c, const std::string& name);
// Throws NotFound("scene category", name).
std::int64_t require_category(Connection& c, const std::string& name);
std::optional<CategorySummary> get_category(Connection& c, const std::string& name);
std::vector<CategorySummary> list_categories(Connection& c);
// The names alone (no counts), at most `limit`, in name order.
std::vector<std::string> category_names(Connection& c, int limit);
bool delete_category(Connection& c, const std::string& name);

// Stores the snapshots in order. Returns the demonstration id.
std::int64_t add_demonstration(Connection& c, std::int64_t category_id,
                               const std::vector<scene::Snapshot>& snapshots,
                               const std::string& source);
std::vector<DemonstrationSummary> list_demonstrations(Connection& c, const std::string& category);
std::optional<DemonstrationSummary> get_demonstration_summary(Connection& c,
                                                              const std::string& category,
                                                              std::int64_t id);
std::vector<scene::Snapshot> load_snapshots(Connection& c, std::int64_t demonstration_id);
bool delete_demonstration(Connection& c, const std::string& category, std::int64_t id);

// All snapshots of a category, demonstrations in id order, snapshots in index order.
scene::Demonstration load_category_demonstration(Connection& c, const std::string& category);

}  // namespace asr::storage
