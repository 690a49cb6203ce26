// libFuzzer: the asr-ros ISM database importer on arbitrary files (corrupt, truncated, foreign
// schemas, hostile values). Invalid input must end as a 422-kind error (InvalidArgument) or a
// Conflict, and the target database must stay consistent.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "engine/common/error.hpp"
#include "storage/database.hpp"
#include "storage/import/importers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("asr-fuzz-sqlite-" + std::to_string(::getpid()));
  static const bool made = std::filesystem::create_directories(dir);
  (void)made;
  static asr::storage::Database db((dir / "target.sqlite").string());
  const auto source = dir / "source.sqlite";
  std::filesystem::remove(source);
  std::ofstream(source, std::ios::binary)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  auto c = db.acquire();
  try {
    asr::storage::ImportOptions options;
    options.replace = true;  // the same names again replace, so the database stays small
    (void)asr::storage::import_asr_ros_database(*c, source.string(), options);
  } catch (const asr::InvalidArgument&) {
  } catch (const asr::Conflict&) {
  }
  return 0;
}
