#include "storage/import/xml_reader.hpp"

#include <pugixml.hpp>

#include "engine/common/error.hpp"

namespace asr::storage::xml {

namespace {

[[noreturn]] void fail(std::ptrdiff_t offset, const std::string& what) {
  throw InvalidArgument("/", "malformed XML at byte " + std::to_string(offset) + ": " + what);
}

Element convert(const pugi::xml_node& node, int depth) {
  if (depth > kMaxDepth) {
    fail(node.offset_debug(), "elements nested deeper than " + std::to_string(kMaxDepth));
  }
  Element e;
  e.name = node.name();
  for (const pugi::xml_attribute& a : node.attributes()) {
    if (!e.attributes.emplace(a.name(), a.value()).second) {
      fail(node.offset_debug(), "attribute '" + std::string(a.name()) + "' given twice");
    }
  }
  for (const pugi::xml_node& child : node.children()) {
    switch (child.type()) {
      case pugi::node_element:
        e.children.push_back(convert(child, depth + 1));
        break;
      case pugi::node_pcdata:
      case pugi::node_cdata:
        e.text += child.value();
        break;
      default:  // comments and processing instructions carry nothing the formats use
        break;
    }
  }
  return e;
}

}  // namespace

Element parse(std::string_view text) {
  pugi::xml_document doc;
  // pugixml's defaults (escapes, CDATA, end-of-line normalisation) keep parse_doctype off: a
  // DTD is skipped unread.
  const unsigned options = pugi::parse_default | pugi::parse_declaration;
  const pugi::xml_parse_result r =
      doc.load_buffer(text.data(), text.size(), options, pugi::encoding_utf8);
  if (!r) fail(r.offset, r.description());
  pugi::xml_node root;
  for (const pugi::xml_node& n : doc.children()) {
    if (n.type() != pugi::node_element) continue;
    if (root) fail(n.offset_debug(), "content after the root element");
    root = n;
  }
  if (!root) fail(0, "expected a root element");
  return convert(root, 1);
}

}  // namespace asr::storage::xml
