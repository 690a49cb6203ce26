#pragma once
// A fresh directory under the system temp dir, removed with everything in it at scope exit.
#include <string>

namespace asr::test {

class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// data/asr-ros/<relative>: the vendored asr-ros recordings, worlds, map and robot parameters.
std::string asr_ros_data(const std::string& relative);

// data/asr-ros-objects[/<relative>]: the vendored asr-ros object metadata (GPL, a separate folder).
std::string asr_ros_objects(const std::string& relative = "");

// The whole file as bytes ("" if it cannot be read).
std::string slurp(const std::string& path);

}  // namespace asr::test
