#include "server/service/references.hpp"

#include <algorithm>
#include <cctype>

#include "engine/common/error.hpp"
#include "storage/environment_store.hpp"
#include "storage/scene_store.hpp"

namespace asr::server {

namespace {

constexpr std::size_t kMaxHints = 3;
// What one hint may cost, whatever a client sends: names longer than this are nobody's typo,
// and only this many stored names are compared (in name order).
constexpr std::size_t kMaxComparedLength = 64;
constexpr int kMaxComparedNames = 5000;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return s;
}

// Levenshtein distance of the lower-cased names, two rows.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t swap = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, swap});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

std::vector<std::string> closest_names(const std::string& name,
                                       const std::vector<std::string>& known) {
  if (name.size() > kMaxComparedLength) return {};
  const std::string wanted = lower(name);
  const std::size_t limit = std::max<std::size_t>(2, name.size() / 3);
  std::vector<std::pair<std::size_t, std::size_t>> near;  // (distance, index into known)
  for (std::size_t i = 0; i < known.size(); ++i) {
    const std::string k = lower(known[i]);
    if (k.size() > name.size() + limit || k.size() + limit < name.size()) continue;
    const std::size_t d = k == wanted ? 0 : edit_distance(wanted, k);
    if (d <= limit) near.emplace_back(d, i);
  }
  std::stable_sort(near.begin(), near.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  // A name equal but for case is the answer; nearer names than that there are none.
  if (!near.empty() && near.front().first == 0)
    near.erase(std::remove_if(near.begin(), near.end(), [](const auto& n) { return n.first > 0; }),
               near.end());
  std::vector<std::string> out;
  for (const auto& [d, i] : near) {
    if (out.size() == kMaxHints) break;
    out.push_back(known[i]);
  }
  return out;
}

std::string unknown_name_detail(const std::string& kind, const std::string& name,
                                const std::vector<std::string>& known) {
  std::string detail = kind + " '" + name + "' not found";
  if (known.empty()) return detail + "; none exists yet";
  const auto hints = closest_names(name, known);
  if (hints.empty()) return detail;
  detail += "; did you mean ";
  for (std::size_t i = 0; i < hints.size(); ++i) {
    if (i > 0) detail += i + 1 == hints.size() ? " or " : ", ";
    detail += "'" + hints[i] + "'";
  }
  detail += "?";
  if (lower(hints.front()) == lower(name)) detail += " (names are case-sensitive)";
  return detail;
}

void require_environment_reference(storage::Connection& c, const std::string& name,
                                   const std::string& pointer) {
  if (storage::environment_version(c, name)) return;
  throw InvalidArgument(
      pointer,
      unknown_name_detail("environment", name, storage::environment_names(c, kMaxComparedNames)));
}

void require_category_reference(storage::Connection& c, const std::string& name,
                                const std::string& pointer) {
  if (storage::get_category(c, name)) return;
  throw InvalidArgument(
      pointer,
      unknown_name_detail("scene category", name, storage::category_names(c, kMaxComparedNames)));
}

}  // namespace asr::server
