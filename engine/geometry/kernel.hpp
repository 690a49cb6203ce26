#pragma once
// The normalisation kernel of seed §4.6.1 / ALGORITHMS.md §0.4:
// f(x, m) = ½ + ½·cos(π·x/m) for 0 ≤ x < m, else 0. Monotone from 1 at 0 to 0 at m.
#include <cmath>

#include "engine/geometry/pose.hpp"

namespace asr::geometry {

inline double kernel(double x, double max) {
  if (!(max > 0.0) || x < 0.0 || x >= max) return 0.0;
  return 0.5 + 0.5 * std::cos(kPi * x / max);
}

}  // namespace asr::geometry
