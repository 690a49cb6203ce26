#pragma once
// A small, strict XML reader for the flat asr-ros formats (world files, bounding boxes,
// marker lists): elements, attributes, text, comments, the XML declaration and the five
// predefined entities. No DTDs, namespaces or CDATA. Throws asr::InvalidArgument on
// malformed input, naming the byte offset.
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace asr::storage::xml {

struct Element {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string text;  // concatenated character data directly inside this element
  std::vector<Element> children;

  const std::string* attribute(const std::string& key) const {
    auto it = attributes.find(key);
    return it == attributes.end() ? nullptr : &it->second;
  }
};

// Parses a document and returns its root element. Nesting deeper than 64 is rejected.
Element parse(std::string_view text);

}  // namespace asr::storage::xml
