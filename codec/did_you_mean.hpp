#pragma once
// "Did you mean …": the known name closest to a mistyped one, for command-line and API errors.
#include <optional>
#include <string>
#include <vector>

namespace asr::codec {

// Edit distance (insertions, deletions, substitutions; letters compared without case).
std::size_t edit_distance(const std::string& a, const std::string& b);

// The name of `known` closest to `word`, if it is close enough to be a typo of it: at most a
// third of the longer name's letters (rounded up) differ, or the two differ only in case.
// Ties go to the earlier name.
std::optional<std::string> closest_name(const std::string& word,
                                        const std::vector<std::string>& known);

}  // namespace asr::codec
