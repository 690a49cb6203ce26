#include "storage/import/text_numbers.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/common/error.hpp"

namespace asr::storage {

std::vector<double> parse_numbers(std::string_view text, std::string_view separators,
                                  const std::string& what) {
  std::vector<double> out;
  std::string token;
  auto flush = [&] {
    if (token.empty()) return;
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size() || !std::isfinite(v) || errno == ERANGE) {
      throw InvalidArgument("/", what + ": '" + token + "' is not a finite number");
    }
    out.push_back(v);
    token.clear();
  };
  for (char c : text) {
    if (std::isspace(static_cast<unsigned char>(c)) ||
        separators.find(c) != std::string_view::npos) {
      flush();
    } else {
      token += c;
    }
  }
  flush();
  return out;
}

std::string read_file(const std::string& path, std::size_t max_bytes) {
  // Only regular files, read up to the cap (a device such as /dev/zero never ends).
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InvalidArgument("/", "'" + path + "' is not a regular file");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || size > max_bytes) {
    throw InvalidArgument("/",
                          "'" + path + "' is larger than " + std::to_string(max_bytes) + " bytes");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument("/", "cannot read '" + path + "'");
  std::string s(static_cast<std::size_t>(size), '\0');
  in.read(s.data(), static_cast<std::streamsize>(size));
  s.resize(static_cast<std::size_t>(in.gcount()));
  return s;
}

std::string read_head(const std::string& path, std::size_t n) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument("/", "cannot read '" + path + "'");
  std::string s(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<std::size_t>(in.gcount()));
  return s;
}

}  // namespace asr::storage
