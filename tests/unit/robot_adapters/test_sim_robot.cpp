#include <catch2/catch.hpp>

#include "robot_adapters/sim/sim_robot.hpp"

using namespace asr;
using namespace asr::robot_adapters;
using geometry::deg_to_rad;
using geometry::Pose;

namespace {

// A box in front of the robot at the view centre (0.95 m ahead at head height), lines facing
// the robot.
scene::ObjectPlacement box_ahead(double lateral = 0.0, double distance = 0.95) {
  scene::ObjectPlacement p;
  p.type = "Box";
  p.instance_id = "1";
  // Object frame: lines of sight around (0,0,-1) rotated to face −x (towards the robot).
  p.pose = Pose(
      Eigen::Vector3d(distance, lateral, 1.41),
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(-1, 0, 0)));
  return p;
}

std::map<std::string, scene::ObjectTypeInfo> box_type(double half = 0.05) {
  scene::ObjectTypeInfo t;
  t.type = "Box";
  t.bounding_box = scene::cube_corners(half);
  t.detection_seconds = 3.0;
  return {{"Box", t}};
}

}  // namespace

TEST_CASE("a box inside a frustum facing the camera is detected", "[sim]") {
  SimRobot sim({box_ahead()}, box_type(), {}, {0, 0, 0, 0, 0});
  const auto d = sim.detect({"Box"});
  REQUIRE(d.objects.size() == 1);
  CHECK(d.objects[0].instance_id == "1");
  CHECK(d.objects[0].pose.is_approx(box_ahead().pose, 0.0, 0.0));
  CHECK(d.seconds == Approx(2.0 + 3.0));
  CHECK(sim.detect({"Other"}).objects.empty());
  CHECK(sim.detect({}).seconds == Approx(2.0));
}

TEST_CASE("a corner outside both frusta, or lines facing away, means no detection", "[sim]") {
  // Near the edge of the 30° field: a big box pokes out of both frusta.
  // At 0.25 m to the left, a 4 cm box fits the left camera's frustum; a 16 cm box has a corner
  // beyond it (and beyond the right camera's).
  SimRobot small({box_ahead(0.25)}, box_type(0.02), {}, {0, 0, 0, 0, 0});
  CHECK(small.detect({"Box"}).objects.size() == 1);
  SimRobot big({box_ahead(0.25)}, box_type(0.08), {}, {0, 0, 0, 0, 0});
  CHECK(big.detect({"Box"}).objects.empty());
  // Lines pointing away from the camera (every line more than 64° off).
  auto away = box_ahead();
  away.pose.orientation =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, 0));
  SimRobot back({away}, box_type(), {}, {0, 0, 0, 0, 0});
  CHECK(back.detect({"Box"}).objects.empty());
}

TEST_CASE("move time = max(base, PTU) by the timing model", "[sim]") {
  SimRobot sim({}, {}, {}, {0, 0, 0, 0, 0});
  const robot::RobotConfiguration goal{1.0, 0.0, geometry::kPi / 2, 0.2, -0.3};
  // Base: turn 0, drive 1 m at 0.35 m/s, turn 90° at 1 rad/s. PTU: max(0.2, 0.3) at 1 rad/s.
  const double base = 1.0 / 0.35 + geometry::kPi / 2;
  CHECK(sim.move_seconds({0, 0, 0, 0, 0}, goal) == Approx(std::max(base, 0.3)));
  const auto m = sim.move_to(goal);
  CHECK(m.reached);
  CHECK(m.seconds == Approx(base));
  CHECK(sim.state().configuration.x == 1.0);
  // Turning on the spot: PTU-limited.
  CHECK(sim.move_seconds({0, 0, 0, 0, 0}, {0, 0, 0.1, 0.3, 0}) == Approx(0.3));
}

TEST_CASE("noise is reproducible with a seed, and off by default", "[sim]") {
  SimOptions noisy;
  noisy.pos_noise_m = 0.005;
  noisy.rot_noise_rad = 0.02;
  noisy.seed = 7;
  SimRobot a({box_ahead()}, box_type(0.02), noisy, {0, 0, 0, 0, 0});
  SimRobot b({box_ahead()}, box_type(0.02), noisy, {0, 0, 0, 0, 0});
  const auto da = a.detect({"Box"}), db = b.detect({"Box"});
  REQUIRE(da.objects.size() == 1);
  REQUIRE(db.objects.size() == 1);
  CHECK(da.objects[0].pose.is_approx(db.objects[0].pose, 0.0, 0.0));
  CHECK_FALSE(da.objects[0].pose.is_approx(box_ahead().pose, 1e-6, 1e-6));
  SimOptions drop;
  drop.dropout = 1.0;
  SimRobot c({box_ahead()}, box_type(0.02), drop, {0, 0, 0, 0, 0});
  CHECK(c.detect({"Box"}).objects.empty());
}
