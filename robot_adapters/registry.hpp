#pragma once
// The robot adapters this build provides, by name (the session resource picks one).
// The simulated MILD ("sim") and the HTTP bridge ("http") implement the engine's robot port;
// the HTTP bridge arrives with the real-robot issue; sessions drive them through the port.
#include <string>
#include <vector>

namespace asr::robot_adapters {

struct AdapterInfo {
  std::string name;
  std::string description;
  bool available;
};

std::vector<AdapterInfo> adapters();

}  // namespace asr::robot_adapters
