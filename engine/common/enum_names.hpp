#pragma once
// The names of an enum's values in one table, read both ways: value → name for writers,
// name → value for readers (nullopt for a name that is none of them).
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace asr {

template <class E, std::size_t N>
class EnumNames {
 public:
  constexpr explicit EnumNames(std::array<std::pair<E, std::string_view>, N> names)
      : names_(names) {}

  constexpr std::string_view name(E value) const {
    for (const auto& [v, n] : names_) {
      if (v == value) return n;
    }
    return names_.front().second;
  }
  constexpr std::optional<E> parse(std::string_view name) const {
    for (const auto& [v, n] : names_) {
      if (n == name) return v;
    }
    return std::nullopt;
  }
  // "a, b or c", for messages.
  std::string choices() const {
    std::string out;
    for (std::size_t i = 0; i < N; ++i) {
      if (i > 0) out += i + 1 == N ? " or " : ", ";
      out += names_[i].second;
    }
    return out;
  }

 private:
  std::array<std::pair<E, std::string_view>, N> names_;
};

}  // namespace asr
