#include "codec/did_you_mean.hpp"

#include <algorithm>
#include <cctype>

namespace asr::codec {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  const auto same = [](char x, char y) {
    return std::tolower(static_cast<unsigned char>(x)) ==
           std::tolower(static_cast<unsigned char>(y));
  };
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] =
          std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same(a[i - 1], b[j - 1]) ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::optional<std::string> closest_name(const std::string& word,
                                        const std::vector<std::string>& known) {
  constexpr std::size_t kLongest = 256;  // longer words are no typo of a name
  if (word.size() > kLongest) return std::nullopt;
  std::optional<std::string> best;
  std::size_t best_distance = 0;
  for (const auto& name : known) {
    if (name == word || name.size() > kLongest) continue;
    const std::size_t d = edit_distance(word, name);
    const std::size_t allowed =
        std::max<std::size_t>(1, (std::max(word.size(), name.size()) + 2) / 3);
    if (d > allowed) continue;
    if (!best || d < best_distance) {
      best = name;
      best_distance = d;
    }
  }
  return best;
}

}  // namespace asr::codec
