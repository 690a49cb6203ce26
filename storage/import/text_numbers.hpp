#pragma once
// Strict number lists for the text formats of the importers.
#include <string>
#include <string_view>
#include <vector>

namespace asr::storage {

// Splits on any of `separators` (and whitespace), parses each token as a finite double.
// Throws InvalidArgument("/", "<what>: ...") on a token that is not a finite number.
std::vector<double> parse_numbers(std::string_view text, std::string_view separators,
                                  const std::string& what);

std::string read_file(const std::string& path, std::size_t max_bytes);
// The first `n` bytes of a file (fewer if it is shorter).
std::string read_head(const std::string& path, std::size_t n);

}  // namespace asr::storage
