// libFuzzer: the asr-ros text formats (world XML, bounding-box XML through the XML reader,
// .nv.txt lines of sight). Invalid input must end as asr::InvalidArgument, nothing else.
#include <cstdint>
#include <string_view>

#include "engine/common/error.hpp"
#include "storage/import/importers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)asr::storage::parse_world_xml(text);
  } catch (const asr::InvalidArgument&) {
  }
  try {
    (void)asr::storage::parse_lines_of_sight(text);
  } catch (const asr::InvalidArgument&) {
  }
  try {
    (void)asr::storage::parse_offset(text, "offset");
  } catch (const asr::InvalidArgument&) {
  }
  return 0;
}
