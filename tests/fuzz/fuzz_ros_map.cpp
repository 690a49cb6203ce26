// libFuzzer: the ROS map reader (map_server YAML + PGM image). The input is split at the first
// NUL byte into the YAML and the image, written to files as the importer reads them.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "engine/common/error.hpp"
#include "storage/import/importers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("asr-fuzz-map-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string input(reinterpret_cast<const char*>(data), size);
  const auto nul = input.find('\0');
  std::string yaml = input.substr(0, nul);
  const std::string image = nul == std::string::npos ? "" : input.substr(nul + 1);
  // The image name in the YAML is replaced by the file written here (no other file is read).
  yaml += "\nimage: map.pgm\n";
  std::ofstream(dir / "map.yaml", std::ios::binary) << yaml;
  std::ofstream(dir / "map.pgm", std::ios::binary) << image;
  try {
    (void)asr::storage::load_ros_map((dir / "map.yaml").string());
  } catch (const asr::InvalidArgument&) {
  }
  return 0;
}
