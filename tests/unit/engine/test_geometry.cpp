#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "engine/geometry/kernel.hpp"
#include "engine/geometry/pose.hpp"

using namespace asr::geometry;

namespace {
Eigen::Quaterniond random_quaternion(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}
Pose random_pose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  return Pose(Eigen::Vector3d(u(rng), u(rng), u(rng)), random_quaternion(rng));
}
}  // namespace

TEST_CASE("kernel f(x, m) has the documented shape", "[geometry]") {
  CHECK(kernel(0.0, 2.0) == Approx(1.0));
  CHECK(kernel(1.0, 2.0) == Approx(0.5));
  CHECK(kernel(2.0, 2.0) == 0.0);
  CHECK(kernel(3.0, 2.0) == 0.0);
  double prev = 1.0;
  for (int i = 1; i <= 100; ++i) {
    const double v = kernel(i * 0.02, 2.0);
    CHECK(v <= prev);
    prev = v;
  }
}

TEST_CASE("pose compose and inverse round-trip", "[geometry]") {
  std::mt19937_64 rng(42);
  for (int i = 0; i < 200; ++i) {
    const Pose a = random_pose(rng);
    const Pose b = random_pose(rng);
    CHECK(a.compose(a.inverse()).is_approx(Pose::identity(), 1e-9, 1e-9));
    CHECK(a.inverse().compose(a).is_approx(Pose::identity(), 1e-9, 1e-9));
    // (a·b)⁻¹ = b⁻¹·a⁻¹
    CHECK(a.compose(b).inverse().is_approx(b.inverse().compose(a.inverse()), 1e-9, 1e-9));
    // transforming a point by a·b equals transforming by b, then a
    const Eigen::Vector3d v(0.3, -1.2, 2.0);
    CHECK((a.compose(b).transform_point(v) - a.transform_point(b.transform_point(v))).norm() <
          1e-9);
  }
}

TEST_CASE("angular distance is sign-invariant and between 0 and pi", "[geometry]") {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 200; ++i) {
    const auto q1 = random_quaternion(rng);
    const auto q2 = random_quaternion(rng);
    const Eigen::Quaterniond neg(-q2.w(), -q2.x(), -q2.y(), -q2.z());
    const double d = angular_distance(q1, q2);
    CHECK(d >= 0.0);
    CHECK(d <= kPi + 1e-12);
    CHECK(angular_distance(q1, neg) == Approx(d).margin(1e-12));
    CHECK(angular_distance(q1, q1) == Approx(0.0).margin(1e-7));
  }
  const Eigen::Quaterniond rz(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()));
  CHECK(angular_distance(Eigen::Quaterniond::Identity(), rz) == Approx(0.7));
}

TEST_CASE("normalized_quaternion rejects zero and non-finite input", "[geometry]") {
  CHECK_FALSE(normalized_quaternion(0, 0, 0, 0).has_value());
  CHECK_FALSE(normalized_quaternion(1e-10, 0, 0, 0).has_value());
  CHECK_FALSE(normalized_quaternion(std::nan(""), 0, 0, 1).has_value());
  CHECK_FALSE(normalized_quaternion(INFINITY, 0, 0, 1).has_value());
  auto q = normalized_quaternion(2, 0, 0, 0);
  REQUIRE(q.has_value());
  CHECK(q->w() == Approx(1.0));
  CHECK(canonical(Eigen::Quaterniond(-1, 0, 0, 0)).w() == Approx(1.0));
}

TEST_CASE("shortest arc maps a onto b, including the degenerate cases", "[geometry]") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d a = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const Eigen::Vector3d b = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    CHECK((shortest_arc(a, b) * a - b).norm() < 1e-9);
    CHECK((shortest_arc(a, -a) * a + a).norm() < 1e-9);
    CHECK(angular_distance(shortest_arc(a, a), Eigen::Quaterniond::Identity()) < 1e-12);
  }
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  CHECK((shortest_arc(x, -x) * x + x).norm() < 1e-9);
}

TEST_CASE("angle between vectors, zero-length vectors", "[geometry]") {
  CHECK(angle_between(Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()) == Approx(kPi / 2));
  CHECK(angle_between(Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX()) == Approx(kPi));
  CHECK(angle_between(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY()) == 0.0);
}

TEST_CASE("planar angle wrap stays above -pi and at most pi", "[geometry]") {
  CHECK(wrap_angle(kPi) == Approx(kPi));
  CHECK(wrap_angle(-kPi) == Approx(kPi));
  CHECK(wrap_angle(3 * kPi) == Approx(kPi));
  CHECK(wrap_angle(2 * kPi + 0.1) == Approx(0.1));
  CHECK(wrap_angle(-0.1) == Approx(-0.1));
  CHECK(planar_angle_distance(kPi - 0.1, -kPi + 0.1) == Approx(0.2));
  for (double a = -20.0; a < 20.0; a += 0.37) {
    const double w = wrap_angle(a);
    CHECK(w > -kPi);
    CHECK(w <= kPi);
    CHECK(std::cos(w) == Approx(std::cos(a)).margin(1e-12));
  }
}

TEST_CASE("planar angle wrap equals its definition by fmod, bit for bit", "[geometry][property]") {
  // wrap_angle skips fmod where it would return its argument; the result must not move by a bit
  // (the coverage search's sectors compare it against a threshold).
  const auto by_fmod = [](double a) {
    double r = std::fmod(a, 2.0 * kPi);
    if (r <= -kPi) r += 2.0 * kPi;
    if (r > kPi) r -= 2.0 * kPi;
    return r;
  };
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-8 * kPi, 8 * kPi);
  std::vector<double> angles = {0.0,
                                kPi,
                                -kPi,
                                2 * kPi,
                                -2 * kPi,
                                std::nextafter(2 * kPi, 0.0),
                                std::nextafter(-2 * kPi, 0.0),
                                3 * kPi,
                                -3 * kPi,
                                1e300};
  for (int i = 0; i < 100000; ++i) angles.push_back(u(rng));
  for (double a : angles) {
    INFO(a);
    CHECK(wrap_angle(a) == by_fmod(a));
  }
}

TEST_CASE("world-file Euler angles compose X*Y*Z", "[geometry]") {
  // ALGORITHMS.md §14: Euler (90°, 0°, 90°) maps e_x to e_z; the reversed order would give e_y.
  const auto q = from_euler_xyz_deg(90, 0, 90);
  CHECK((q * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitZ()).norm() < 1e-12);
}

TEST_CASE("the kernel with a polynomial cosine equals the kernel", "[geometry]") {
  for (double max : {0.55, 1.0, 3.0, 1e-3}) {
    const DistanceKernel f(max);
    for (double t = -0.1; t < 1.2; t += 0.00031) {
      CHECK(f(t * max) == Approx(kernel(t * max, max)).margin(1e-13));
    }
    CHECK(f(0.0) == 1.0);
    CHECK(f(max) == 0.0);
    CHECK(f(std::nextafter(max, 0.0)) < 1e-12);
  }
  CHECK(DistanceKernel(0.0)(0.0) == 0.0);
}

TEST_CASE("kernel from the cosine equals the kernel of the angle", "[geometry]") {
  // 18 = 2·3·3, 4, 3, 30 = 2·3·5, 40 = 2³·5, 7 (the recurrence alone), and no integer.
  for (double max_deg : {10.0, 45.0, 60.0, 6.0, 4.5, 180.0 / 7, 33.3}) {
    const double m = deg_to_rad(max_deg);
    for (double a = 0.0; a < deg_to_rad(90.0); a += 0.0037) {
      CHECK(kernel_of_cos(std::cos(a), m) == Approx(kernel(a, m)).margin(1e-9));
    }
  }
  CHECK(kernel_of_cos(1.0, deg_to_rad(10.0)) == Approx(1.0));
  CHECK(kernel_of_cos(-1.0, deg_to_rad(10.0)) == 0.0);
}
