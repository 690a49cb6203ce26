#include "engine/scene/cost_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace asr::scene {

namespace {

// 1-D squared Euclidean distance transform (Felzenszwalb & Huttenlocher).
void edt_1d(const std::vector<double>& f, std::vector<double>& d, std::vector<int>& v,
            std::vector<double>& z) {
  const int n = static_cast<int>(f.size());
  const double inf = std::numeric_limits<double>::infinity();
  int k = 0;
  v[0] = 0;
  z[0] = -inf;
  z[1] = inf;
  for (int q = 1; q < n; ++q) {
    if (f[q] == inf) continue;
    if (f[v[k]] == inf) {
      v[k] = q;
      continue;
    }
    double s;
    for (;;) {
      s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k]);
      if (s > z[k] || k == 0) break;
      --k;
    }
    if (s <= z[k] && k == 0) {
      v[0] = q;
      z[0] = -inf;
      z[1] = inf;
      continue;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = inf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    d[q] = f[v[k]] == inf ? inf : (q - v[k]) * (q - v[k]) + f[v[k]];
  }
}

}  // namespace

CostGrid::CostGrid(const OccupancyGrid& occupancy, int obstacle_threshold, double robot_radius_m,
                   double inflation_m)
    : occupancy_(occupancy), grid_(occupancy) {
  const int w = grid_.width, h = grid_.height;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(static_cast<std::size_t>(w) * h, inf);
  for (std::size_t i = 0; i < dist.size(); ++i) {
    if (occupancy.cells[i] > obstacle_threshold) dist[i] = 0.0;
  }
  const int n = std::max(w, h);
  std::vector<double> f(static_cast<std::size_t>(n)), d(static_cast<std::size_t>(n)),
      z(static_cast<std::size_t>(n) + 1);
  std::vector<int> v(static_cast<std::size_t>(n));
  for (int x = 0; x < w; ++x) {
    f.resize(h);
    d.resize(h);
    for (int y = 0; y < h; ++y) f[y] = dist[static_cast<std::size_t>(y) * w + x];
    edt_1d(f, d, v, z);
    for (int y = 0; y < h; ++y) dist[static_cast<std::size_t>(y) * w + x] = d[y];
  }
  for (int y = 0; y < h; ++y) {
    f.resize(w);
    d.resize(w);
    for (int x = 0; x < w; ++x) f[x] = dist[static_cast<std::size_t>(y) * w + x];
    edt_1d(f, d, v, z);
    for (int x = 0; x < w; ++x) dist[static_cast<std::size_t>(y) * w + x] = d[x];
  }
  for (std::size_t i = 0; i < dist.size(); ++i) {
    const int original = occupancy.cells[i];
    if (original < 0) {
      grid_.cells[i] = -1;
      continue;
    }
    const double meters = std::sqrt(dist[i]) * grid_.resolution_m;
    if (original > obstacle_threshold || meters <= robot_radius_m) {
      grid_.cells[i] = 100;
    } else if (meters < inflation_m) {
      const double t = (meters - robot_radius_m) / std::max(1e-12, inflation_m - robot_radius_m);
      grid_.cells[i] = static_cast<std::int8_t>(std::clamp(std::lround(99.0 - 98.0 * t), 1L, 99L));
    } else {
      grid_.cells[i] = 0;
    }
  }
}

int CostGrid::value_at(double x, double y) const {
  const auto v = grid_.value_at(x, y);
  return v ? *v : -1;
}

int CostGrid::occupancy_at(double x, double y) const {
  const auto v = occupancy_.value_at(x, y);
  return v ? *v : -1;
}

}  // namespace asr::scene
