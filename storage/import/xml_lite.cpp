#include "storage/import/xml_lite.hpp"

#include <cctype>

#include "engine/common/error.hpp"

namespace asr::storage::xml {

namespace {

class Parser {
 public:
  explicit Parser(std::string_view t) : t_(t) {}

  Element document() {
    skip_misc();
    if (!starts("<")) fail("expected a root element");
    Element root = element(0);
    skip_misc();
    if (pos_ != t_.size()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& what) {
    throw InvalidArgument("/", "malformed XML at byte " + std::to_string(pos_) + ": " + what);
  }
  bool starts(std::string_view s) const { return t_.substr(pos_, s.size()) == s; }
  void skip_ws() {
    while (pos_ < t_.size() && std::isspace(static_cast<unsigned char>(t_[pos_]))) ++pos_;
  }
  void skip_until(std::string_view end) {
    auto e = t_.find(end, pos_);
    if (e == std::string_view::npos) fail("unterminated '" + std::string(end) + "'");
    pos_ = e + end.size();
  }
  // Whitespace, comments, processing instructions and the XML declaration.
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (starts("<!--")) {
        skip_until("-->");
      } else if (starts("<?")) {
        skip_until("?>");
      } else if (starts("<!")) {
        fail("DTDs and CDATA are not supported");
      } else {
        return;
      }
    }
  }
  std::string name() {
    const std::size_t b = pos_;
    while (pos_ < t_.size()) {
      const char c = t_[pos_];
      if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
          c == ':') {
        ++pos_;
      } else {
        break;
      }
    }
    if (b == pos_) fail("expected a name");
    return std::string(t_.substr(b, pos_ - b));
  }
  std::string decode(std::string_view raw) {
    std::string out;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] != '&') {
        out += raw[i];
        continue;
      }
      auto semi = raw.find(';', i);
      if (semi == std::string_view::npos) fail("unterminated entity");
      const auto ent = raw.substr(i + 1, semi - i - 1);
      if (ent == "amp")
        out += '&';
      else if (ent == "lt")
        out += '<';
      else if (ent == "gt")
        out += '>';
      else if (ent == "quot")
        out += '"';
      else if (ent == "apos")
        out += '\'';
      else
        fail("unknown entity '&" + std::string(ent) + ";'");
      i = semi;
    }
    return out;
  }
  Element element(int depth) {
    if (depth > 64) fail("nesting deeper than 64");
    ++pos_;  // '<'
    Element e;
    e.name = name();
    for (;;) {
      skip_ws();
      if (starts("/>")) {
        pos_ += 2;
        return e;
      }
      if (starts(">")) {
        ++pos_;
        break;
      }
      std::string key = name();
      skip_ws();
      if (!starts("=")) fail("expected '=' after attribute '" + key + "'");
      ++pos_;
      skip_ws();
      if (pos_ >= t_.size() || (t_[pos_] != '"' && t_[pos_] != '\'')) fail("expected a quote");
      const char q = t_[pos_++];
      auto end = t_.find(q, pos_);
      if (end == std::string_view::npos) fail("unterminated attribute value");
      e.attributes[key] = decode(t_.substr(pos_, end - pos_));
      pos_ = end + 1;
    }
    for (;;) {
      auto lt = t_.find('<', pos_);
      if (lt == std::string_view::npos) fail("unterminated element '" + e.name + "'");
      e.text += decode(t_.substr(pos_, lt - pos_));
      pos_ = lt;
      if (starts("</")) {
        pos_ += 2;
        std::string closing = name();
        if (closing != e.name) fail("'</" + closing + ">' closes '<" + e.name + ">'");
        skip_ws();
        if (!starts(">")) fail("expected '>'");
        ++pos_;
        return e;
      }
      if (starts("<!--")) {
        skip_until("-->");
      } else if (starts("<?")) {
        skip_until("?>");
      } else if (starts("<!")) {
        fail("DTDs and CDATA are not supported");
      } else {
        e.children.push_back(element(depth + 1));
      }
    }
  }

  std::string_view t_;
  std::size_t pos_ = 0;
};

}  // namespace

Element parse(std::string_view text) {
  return Parser(text).document();
}

}  // namespace asr::storage::xml
