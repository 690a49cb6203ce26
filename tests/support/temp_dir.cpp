#include "tests/support/temp_dir.hpp"

#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace asr::test {

TempDir::TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "asr-test-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  path_ = tmpl;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string asr_ros_data(const std::string& relative) {
  return std::string(ASR_DATA_DIR) + "/asr-ros/" + relative;
}

std::string asr_ros_objects(const std::string& relative) {
  const std::string base = std::string(ASR_DATA_DIR) + "/asr-ros-objects";
  return relative.empty() ? base : base + "/" + relative;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace asr::test
