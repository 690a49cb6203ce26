#include "server/cli/config.hpp"

#include "server/cli/cli.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "engine/common/error.hpp"
#include "storage/import/text_numbers.hpp"

namespace asr::server {

std::vector<double> parse_numbers(const std::string& text, const std::string& what,
                                  std::size_t min_count, std::size_t max_count) {
  std::vector<double> out;
  try {
    out = storage::parse_numbers(text, ",", what);  // the importers' number lists
  } catch (const InvalidArgument& e) {
    throw std::invalid_argument(e.what());
  }
  if (out.size() < min_count || out.size() > max_count)
    throw std::invalid_argument(what + " needs " + std::to_string(min_count) + " to " +
                                std::to_string(max_count) + " comma-separated numbers");
  return out;
}

storage::ImportOptions import_options(const ImportConfig& config) {
  storage::ImportOptions o;
  o.replace = config.replace;
  o.environment = config.environment;
  if (!config.offset.empty()) {
    try {
      o.offset = storage::parse_offset(config.offset, "--offset");
    } catch (const InvalidArgument& e) {
      throw std::invalid_argument(e.what());
    }
  }
  return o;
}

std::vector<storage::SeedStep> read_seed_manifest(const std::string& manifest_path) {
  namespace fs = std::filesystem;
  std::ifstream in(manifest_path);
  if (!in) throw std::invalid_argument("cannot read the manifest '" + manifest_path + "'");
  const fs::path base = fs::path(manifest_path).parent_path();
  std::vector<storage::SeedStep> steps;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string where = manifest_path + ":" + std::to_string(number) + ": ";
    std::istringstream words(line);
    std::vector<std::string> args;
    for (std::string w; words >> w;) args.push_back(w);
    if (args.empty() || args[0].starts_with("#")) continue;
    try {
      for (const auto& a : args) {
        if (a == "--db") throw std::invalid_argument("--db has no place in a manifest");
      }
      ImportConfig c = parse_import_args(args);
      storage::SeedStep step{import_options(c), {}};
      for (const auto& f : c.files) {
        const fs::path p = base / f;
        if (!fs::exists(p)) throw std::invalid_argument("'" + p.string() + "' does not exist");
        step.paths.push_back(p.string());
      }
      steps.push_back(std::move(step));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + e.what());
    }
  }
  return steps;
}

}  // namespace asr::server
