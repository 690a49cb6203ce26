// A function of server/ fits on a screen or is split into named stages (docs/ARCHITECTURE.md):
// no function body there is longer than kMaxLines.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

constexpr int kMaxLines = 80;

// The text with comments, string and character literals blanked (newlines kept), so that braces
// inside them do not count.
std::string code_only(const std::string& s) {
  std::string out = s;
  enum class In { Code, Line, Block, String, Char, Raw } in = In::Code;
  std::string raw_end;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    const char next = i + 1 < s.size() ? s[i + 1] : '\0';
    auto blank = [&](std::size_t k) {
      if (out[k] != '\n') out[k] = ' ';
    };
    switch (in) {
      case In::Code:
        if (c == '/' && next == '/')
          in = In::Line, blank(i);
        else if (c == '/' && next == '*')
          in = In::Block, blank(i);
        else if (c == 'R' && next == '"' &&
                 (i == 0 || !std::isalnum(static_cast<unsigned char>(s[i - 1])))) {
          const std::size_t open = s.find('(', i);
          raw_end = ")" + s.substr(i + 2, open - i - 2) + "\"";
          in = In::Raw;
          for (std::size_t k = i; k <= open && k < s.size(); ++k) blank(k);
          i = open;
        } else if (c == '"')
          in = In::String, blank(i);
        else if (c == '\'' && !(i > 0 && std::isxdigit(static_cast<unsigned char>(s[i - 1]))))
          in = In::Char, blank(i);  // not a digit separator (1'000)
        break;
      case In::Line:
        if (c == '\n')
          in = In::Code;
        else
          blank(i);
        break;
      case In::Block:
        blank(i);
        if (c == '*' && next == '/') blank(i + 1), ++i, in = In::Code;
        break;
      case In::String:
      case In::Char:
        blank(i);
        if (c == '\\') {
          blank(i + 1);
          ++i;
        } else if ((in == In::String && c == '"') || (in == In::Char && c == '\'')) {
          in = In::Code;
        }
        break;
      case In::Raw:
        if (s.compare(i, raw_end.size(), raw_end) == 0) {
          for (std::size_t k = i; k < i + raw_end.size(); ++k) blank(k);
          i += raw_end.size() - 1;
          in = In::Code;
        } else {
          blank(i);
        }
        break;
    }
  }
  return out;
}

struct Body {
  int first_line, lines;
};

// Bodies of functions at namespace scope (and member functions defined out of class): a brace
// at the depth of the enclosing namespaces whose head ends in ')' (or const/noexcept/override).
std::vector<Body> function_bodies(const std::string& code) {
  std::vector<Body> out;
  int line = 1, depth = 0, namespaces = 0;
  std::vector<std::pair<int, bool>> open;  // line, is a function body
  std::size_t head_start = 0;
  for (std::size_t i = 0; i < code.size(); ++i) {
    const char c = code[i];
    if (c == '\n') ++line;
    if (c == ';' && depth == namespaces) head_start = i + 1;
    if (c == '{') {
      std::string head = code.substr(head_start, i - head_start);
      while (!head.empty() && std::isspace(static_cast<unsigned char>(head.back())))
        head.pop_back();
      const bool is_namespace = depth == namespaces && head.find("namespace") != std::string::npos;
      const bool is_function = depth == namespaces && !is_namespace &&
                               (head.ends_with(")") || head.ends_with("const") ||
                                head.ends_with("noexcept") || head.ends_with("override")) &&
                               head.find('=') == std::string::npos;
      if (is_namespace) ++namespaces;
      open.emplace_back(line, is_function);
      ++depth;
      head_start = i + 1;
    } else if (c == '}') {
      if (open.empty()) continue;
      const auto [first, is_function] = open.back();
      open.pop_back();
      --depth;
      if (depth < namespaces) namespaces = depth;
      if (is_function) out.push_back({first, line - first + 1});
      if (depth == namespaces) head_start = i + 1;
    }
  }
  return out;
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("the length check finds function bodies and skips braces in text", "[repository]") {
  const std::string code =
      "namespace a {\nint f(int x) {\n  return x; // }\n}\nstruct S { int y; };\n"
      "const char* t = \"{{{\";\nvoid g() const {\n  if (1) {\n  }\n}\n}  // namespace a\n";
  const auto bodies = function_bodies(code_only(code));
  REQUIRE(bodies.size() == 2);
  CHECK(bodies[0].first_line == 2);
  CHECK(bodies[0].lines == 3);
  CHECK(bodies[1].first_line == 7);
  CHECK(bodies[1].lines == 4);
}

TEST_CASE("no function of server/ is longer than 80 lines", "[repository]") {
  const fs::path root = ASR_SOURCE_DIR;
  int functions = 0;
  for (const auto& e : fs::recursive_directory_iterator(root / "server")) {
    if (!e.is_regular_file() || e.path().extension() != ".cpp") continue;
    for (const auto& b : function_bodies(code_only(read_all(e.path())))) {
      ++functions;
      INFO(fs::relative(e.path(), root).string()
           << ":" << b.first_line << " is " << b.lines << " lines long");
      CHECK(b.lines <= kMaxLines);
    }
  }
  CHECK(functions > 200);  // the scan sees the server's functions at all
}
