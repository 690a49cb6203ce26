#pragma once
// The XML of the flat asr-ros formats (world files, bounding boxes, marker lists), read with
// pugixml into a small tree the importers walk: elements, attributes and their text. Character
// references, the predefined entities and CDATA are understood; a DOCTYPE is skipped and never
// expanded (no entities of a DTD, so no entity bombs). Throws asr::InvalidArgument on malformed
// input, naming the byte offset.
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace asr::storage::xml {

struct Element {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string text;  // concatenated character data (text and CDATA) directly inside this element
  std::vector<Element> children;

  const std::string* attribute(const std::string& key) const {
    auto it = attributes.find(key);
    return it == attributes.end() ? nullptr : &it->second;
  }
};

// Elements nested deeper than this are refused (the formats are two or three levels deep).
inline constexpr int kMaxDepth = 64;

// Parses a document with exactly one root element and returns it.
Element parse(std::string_view text);

}  // namespace asr::storage::xml
