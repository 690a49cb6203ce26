#pragma once
// The asr-ros recordings and models, imported once per test binary through storage.
#include <map>
#include <string>

#include "engine/ism/ism_model.hpp"
#include "engine/scene/observation.hpp"

namespace asr::test {

struct Dataset {
  std::map<std::string, scene::Demonstration> demos;
  std::map<std::string, ism::IsmTree> imported;
};

// data/asr-ros/<relative> (an asr-ros database), cached.
const Dataset& load_dataset(const std::string& relative);

scene::Snapshot without(const scene::Snapshot& s, const std::string& type);

}  // namespace asr::test
