#include "robot_adapters/registry.hpp"

namespace asr::robot_adapters {

std::vector<AdapterInfo> adapters() {
  return {
      {"sim", "simulated MILD robot (ALGORITHMS.md §11)", true},
      {"http", "real robot behind the robot-adapter HTTP protocol", false},
  };
}

}  // namespace asr::robot_adapters
