#include <catch2/catch.hpp>

#include "engine/common/error.hpp"
#include "engine/geometry/pose.hpp"
#include "engine/scene/environment.hpp"
#include "engine/scene/object_type.hpp"
#include "engine/scene/observation.hpp"

using namespace asr;
using namespace asr::scene;

namespace {
ObjectObservation obs(const std::string& type, const std::string& id) {
  ObjectObservation o;
  o.type = type;
  o.instance_id = id;
  return o;
}
std::string pointer_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.pointer();
  }
  return "<no error>";
}
}  // namespace

TEST_CASE("default lines of sight: the axis and its ±30° tilts", "[scene]") {
  const auto lines = default_lines_of_sight();
  REQUIRE(lines.size() == 9);
  CHECK((lines[0] - Eigen::Vector3d(0, 0, -1)).norm() < 1e-12);
  int at_30 = 0, beyond = 0;
  for (const auto& l : lines) {
    CHECK(l.norm() == Approx(1.0));
    const double a = geometry::rad_to_deg(geometry::angle_between(l, Eigen::Vector3d(0, 0, -1)));
    if (std::abs(a - 30.0) < 1e-9) ++at_30;
    if (a > 30.0 + 1e-9) ++beyond;  // tilted about both axes
  }
  CHECK(at_30 == 4);
  CHECK(beyond == 4);
}

TEST_CASE("object type effective values fall back to defaults", "[scene]") {
  ObjectTypeInfo info;
  info.type = "Cup";
  CHECK(info.effective_lines_of_sight().size() == 9);
  const auto box = info.effective_bounding_box();
  for (const auto& c : box) CHECK(c.cwiseAbs().maxCoeff() == Approx(kDefaultBoxHalfExtentM));
  info.lines_of_sight = std::vector<Eigen::Vector3d>{{0, 0, 2}};
  validate_object_type(info, "");
  CHECK((*info.lines_of_sight)[0].norm() == Approx(1.0));
}

TEST_CASE("object type validation names the bad field", "[scene]") {
  ObjectTypeInfo info;
  info.type = "Cup";
  info.lines_of_sight = std::vector<Eigen::Vector3d>{{1, 0, 0}, {0, 0, 0}};
  CHECK(pointer_of([&] { validate_object_type(info, ""); }) == "/lines_of_sight/1");
  info.lines_of_sight.reset();
  info.detection_seconds = 0.0;
  CHECK(pointer_of([&] { validate_object_type(info, ""); }) == "/detection_seconds");
  info.detection_seconds = 1.0;
  info.type = "Cup_sub0";
  CHECK(pointer_of([&] { validate_object_type(info, ""); }) == "/type");
}

TEST_CASE("snapshot validation rejects duplicates and bad observations", "[scene]") {
  Snapshot s{obs("Cup", "1"), obs("Cup", "2"), obs("Plate", "")};
  CHECK_NOTHROW(validate_snapshot(s, "/objects"));
  s.push_back(obs("Cup", "1"));
  CHECK(pointer_of([&] { validate_snapshot(s, "/objects"); }) == "/objects/3");
  Snapshot bad{obs("", "x")};
  CHECK(pointer_of([&] { validate_snapshot(bad, "/o"); }) == "/o/0/type");
  Snapshot sub{obs("scene_sub1", "")};
  CHECK(pointer_of([&] { validate_snapshot(sub, "/o"); }) == "/o/0/type");
  Snapshot w{obs("Cup", "")};
  w[0].weight = 0.0;
  CHECK(pointer_of([&] { validate_snapshot(w, "/o"); }) == "/o/0/weight");
  w[0].weight = 1.0;
  w[0].confidence = 1.5;
  CHECK(pointer_of([&] { validate_snapshot(w, "/o"); }) == "/o/0/confidence");
}

TEST_CASE("category names", "[scene]") {
  CHECK_NOTHROW(validate_category_name("Gedeck_Ende", "/name"));
  CHECK_THROWS_AS(validate_category_name("a_sub0", "/name"), InvalidArgument);
  CHECK_THROWS_AS(validate_category_name("", "/name"), InvalidArgument);
  CHECK_THROWS_AS(validate_category_name("a/b", "/name"), InvalidArgument);
  CHECK_THROWS_AS(validate_category_name(std::string("a\nb"), "/name"), InvalidArgument);
  CHECK_THROWS_AS(validate_category_name(std::string(201, 'x'), "/name"), InvalidArgument);
}

TEST_CASE("occupancy grid lookup follows the ROS convention", "[scene]") {
  OccupancyGrid g;
  g.resolution_m = 0.5;
  g.origin_x_m = -1.0;
  g.origin_y_m = 2.0;
  g.width = 4;
  g.height = 2;
  g.cells = {0, 1, 2, 3, 10, 11, 12, 13};
  CHECK(g.value_at(-1.0, 2.0) == 0);
  CHECK(g.value_at(-0.49, 2.1) == 1);
  CHECK(g.value_at(0.9, 2.9) == 13);
  CHECK_FALSE(g.value_at(1.0, 2.0).has_value());
  CHECK_FALSE(g.value_at(-1.01, 2.0).has_value());
  CHECK_FALSE(g.value_at(0.0, 3.0).has_value());
}

TEST_CASE("environment validation", "[scene]") {
  Environment env;
  env.name = "lab";
  CHECK_NOTHROW(validate_environment(env));
  env.occupancy = OccupancyGrid{};
  env.occupancy->width = 2;
  env.occupancy->height = 2;
  env.occupancy->cells = {0, 0, 0};
  CHECK(pointer_of([&] { validate_environment(env); }) == "/occupancy_grid/cells");
  env.occupancy->cells = {0, 0, 101, 0};
  CHECK(pointer_of([&] { validate_environment(env); }) == "/occupancy_grid/cells/2");
  env.occupancy->cells = {0, -1, 100, 0};
  env.occupancy->resolution_m = -1;
  CHECK(pointer_of([&] { validate_environment(env); }) == "/occupancy_grid/resolution");
}

TEST_CASE("oriented_box recovers a rotated, offset box from its corners in any order", "[scene]") {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d centre(0.01, -0.02, 0.03), half(0.16, 0.02, 0.11);
  std::array<Eigen::Vector3d, 8> corners;
  int i = 0;
  for (double z : {1.0, -1.0})
    for (double x : {-1.0, 1.0})
      for (double y : {1.0, -1.0})
        corners[i++] = centre + R * Eigen::Vector3d(x * half.x(), y * half.y(), z * half.z());
  const auto box = asr::scene::oriented_box(corners);
  CHECK((box.center - centre).norm() < 1e-9);
  // The same box: every corner is ±b1 ±b2 ±b3 from the centre, and the volumes agree.
  CHECK(std::abs(box.half_axes.determinant()) ==
        Approx(half.x() * half.y() * half.z()).epsilon(1e-9));
  for (const auto& c : corners) {
    const Eigen::Vector3d u = box.half_axes.inverse() * (c - box.center);
    CHECK(u.cwiseAbs().maxCoeff() == Approx(1.0).epsilon(1e-9));
    CHECK(u.cwiseAbs().minCoeff() == Approx(1.0).epsilon(1e-9));
  }
  // A cube: any axes, the half extent on each.
  const auto cube = asr::scene::oriented_box(asr::scene::cube_corners(0.05));
  CHECK(std::abs(cube.half_axes.determinant()) == Approx(0.05 * 0.05 * 0.05).epsilon(1e-9));
}
