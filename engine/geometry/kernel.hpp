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

// f(x, m) as kernel() with its cosine from a polynomial instead of std::cos: the planner's u_d,
// evaluated for every orientation of every prediction it rates (std::cos was an eighth of a
// plan). f = ½ + ½·cos(π·t) = cos²(2φ) = (2·cos²φ − 1)² with t = x/m, φ = π·t/4 ∈ [0, π/4);
// cos φ by its Taylor series to φ¹⁴ (the first term left out is below 1e-15 there), evaluated
// in pairs of terms (Estrin) rather than one long chain.
class DistanceKernel {
 public:
  explicit DistanceKernel(double max) : max_(max) {}
  double operator()(double x) const {
    if (!(max_ > 0.0) || x < 0.0 || x >= max_) return 0.0;
    const double phi = 0.25 * kPi * (x / max_);
    const double u = phi * phi, u2 = u * u, u4 = u2 * u2;
    const double p01 = 1.0 - u * (1.0 / 2), p23 = 1.0 / 24 - u * (1.0 / 720),
                 p45 = 1.0 / 40320 - u * (1.0 / 3628800),
                 p67 = 1.0 / 479001600 - u * (1.0 / 87178291200.0);
    const double c = p01 + u2 * p23 + u4 * (p45 + u2 * p67);  // cos φ
    const double c2 = 2.0 * c * c - 1.0;                      // cos 2φ
    return c2 * c2;
  }

 private:
  double max_;
};

// f(∠, m) from the cosine of the angle: ½ + ½·cos(π·acos(c)/m) for acos(c) < m, else 0. When
// π/m is an integer n (10° → 18, 45° → 4) this is ½ + ½·T_n(c), exact up to rounding and much
// cheaper than acos + cos. T_n is composed from its factors, T_ab = T_a ∘ T_b: n = 2^i·3^j·r
// takes i + j short polynomials and r − 1 steps of the Chebyshev recurrence (18 = 2·3·3: three
// polynomials instead of 17 dependent steps). Built once per m for many evaluations.
class CosKernel {
 public:
  explicit CosKernel(double max) : max_(max), cos_max_(std::cos(max)) {
    const double n = kPi / max;
    const double rounded = std::round(n);
    if (!(max > 0.0) || std::abs(n - rounded) >= 1e-9 || rounded < 1 || rounded > 64) return;
    int r = static_cast<int>(rounded);
    for (; r % 3 == 0; r /= 3) ++threes_;
    for (; r % 2 == 0; r /= 2) ++twos_;
    remainder_ = r;
  }
  double operator()(double c) const {
    c = std::min(1.0, std::max(-1.0, c));
    if (!(max_ > 0.0) || !(c > cos_max_)) return 0.0;
    if (remainder_ == 0) return kernel(std::acos(c), max_);
    double t = c;  // T_r(c) by the recurrence, then T_3 and T_2 applied to it
    if (remainder_ > 1) {
      double t0 = 1.0;
      for (int k = 1; k < remainder_; ++k) {
        const double t2 = 2.0 * c * t - t0;
        t0 = t;
        t = t2;
      }
    }
    for (int k = 0; k < threes_; ++k) t = t * (4.0 * t * t - 3.0);
    for (int k = 0; k < twos_; ++k) t = 2.0 * t * t - 1.0;
    return 0.5 + 0.5 * t;
  }

 private:
  double max_, cos_max_;
  int remainder_ = 0;  // 0: π/m is no integer, acos + cos
  int threes_ = 0, twos_ = 0;
};

inline double kernel_of_cos(double c, double max) {
  return CosKernel(max)(c);
}

}  // namespace asr::geometry
