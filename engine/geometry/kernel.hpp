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

// f(∠, m) from the cosine of the angle: ½ + ½·cos(π·acos(c)/m) for acos(c) < m, else 0. When
// π/m is an integer n (10° → 18, 45° → 4) this is ½ + ½·T_n(c) with the Chebyshev recurrence,
// exact up to rounding and much cheaper than acos + cos.
inline double kernel_of_cos(double c, double max) {
  c = std::min(1.0, std::max(-1.0, c));
  if (!(max > 0.0) || !(c > std::cos(max))) return 0.0;
  const double n = kPi / max;
  const double rounded = std::round(n);
  if (std::abs(n - rounded) < 1e-9 && rounded >= 1 && rounded <= 64) {
    double t0 = 1.0, t1 = c;
    for (int k = 1; k < static_cast<int>(rounded); ++k) {
      const double t2 = 2.0 * c * t1 - t0;
      t0 = t1;
      t1 = t2;
    }
    return 0.5 + 0.5 * t1;
  }
  return kernel(std::acos(c), max);
}

}  // namespace asr::geometry
