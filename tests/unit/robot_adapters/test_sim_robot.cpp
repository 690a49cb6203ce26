#include <catch2/catch.hpp>

#include <cmath>

#include "engine/common/error.hpp"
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
  noisy.detector.position_noise_m = 0.005;
  noisy.detector.orientation_noise_rad = 0.02;
  noisy.seed = 7;
  SimRobot a({box_ahead()}, box_type(0.02), noisy, {0, 0, 0, 0, 0});
  SimRobot b({box_ahead()}, box_type(0.02), noisy, {0, 0, 0, 0, 0});
  const auto da = a.detect({"Box"}), db = b.detect({"Box"});
  REQUIRE(da.objects.size() == 1);
  REQUIRE(db.objects.size() == 1);
  CHECK(da.objects[0].pose.is_approx(db.objects[0].pose, 0.0, 0.0));
  CHECK_FALSE(da.objects[0].pose.is_approx(box_ahead().pose, 1e-6, 1e-6));
  SimOptions drop;
  drop.detector.miss_probability = 1.0;
  SimRobot c({box_ahead()}, box_type(0.02), drop, {0, 0, 0, 0, 0});
  CHECK(c.detect({"Box"}).objects.empty());
}

namespace {

// The share of `n` detections of the box ahead (each from a fresh look) that `pred` accepts.
template <class Pred>
double share(SimRobot& sim, int n, Pred pred) {
  int hits = 0;
  for (int i = 0; i < n; ++i) {
    for (const auto& d : sim.detect({"Box"}).objects) hits += pred(d) ? 1 : 0;
  }
  return static_cast<double>(hits) / n;
}

}  // namespace

TEST_CASE("the original's detector: 5 mm and 0.02 rad of noise, 1 % invalid poses", "[sim]") {
  SimOptions o;
  o.detector = detector_preset(DetectorPreset::Original);
  o.seed = 11;
  SimRobot sim({box_ahead()}, box_type(0.02), o, {0, 0, 0, 0, 0});
  const auto truth = box_ahead().pose;
  double sum2 = 0;
  int n = 0, invalid = 0;
  for (int i = 0; i < 4000; ++i) {
    for (const auto& d : sim.detect({"Box"}).objects) {
      const double e = (d.pose.position - truth.position).norm();
      if (e > 0.04) {  // 8 σ of 5 mm: only an invalid pose is this far off
        ++invalid;
        continue;
      }
      sum2 += e * e;
      ++n;
    }
  }
  // E|e|² = 3σ² for three axes of σ 5 mm.
  CHECK(std::sqrt(sum2 / n / 3) == Approx(0.005).epsilon(0.05));
  CHECK(invalid / 4000.0 == Approx(0.01 * 0.95).margin(0.005));  // 0.2·U: a few land close
  CHECK(n + invalid == 4000);                                    // nothing missed, nothing invented
  // A detector that errs says so: sessions then confirm what it finds.
  CHECK_FALSE(sim.capabilities().exact_detector);
  SimOptions misses_only;
  misses_only.detector.miss_probability = 0.5;  // misses put nothing wrong among found objects
  CHECK(SimRobot({box_ahead()}, box_type(0.02), misses_only, {0, 0, 0, 0, 0})
            .capabilities()
            .exact_detector);
  SimOptions false_positives;
  false_positives.detector.false_positive_rate = 0.01;
  CHECK_FALSE(SimRobot({box_ahead()}, box_type(0.02), false_positives, {0, 0, 0, 0, 0})
                  .capabilities()
                  .exact_detector);
}

TEST_CASE("misses grow towards the edge of the view, and ranges are per type", "[sim]") {
  SimOptions o;
  o.detector.edge_miss_probability = 1.0;
  SimRobot centre({box_ahead(0.0, 0.95)}, box_type(0.02), o, {0, 0, 0, 0, 0});
  SimRobot edge({box_ahead(0.0, 1.4)}, box_type(0.02), o, {0, 0, 0, 0, 0});
  const auto all = [](const search::Detection&) { return true; };
  const double at_centre = share(centre, 2000, all);
  const double at_edge = share(edge, 2000, all);
  // At the middle depth facing the camera, u ≈ 1: nearly always seen; near the far plane, u is
  // small: nearly always missed. Exactly the planner's utility decides.
  CHECK(at_centre > 0.9);
  CHECK(at_edge < 0.2);
  CHECK(at_edge > 0.0);
  CHECK(at_centre == Approx(centre.view_utility(box_ahead(0.0, 0.95))).margin(0.03));

  SimOptions ranged;
  ranged.detector.range_m["Box"] = 1.0;
  SimRobot near({box_ahead(0.0, 0.95)}, box_type(0.02), ranged, {0, 0, 0, 0, 0});
  SimRobot far({box_ahead(0.0, 1.2)}, box_type(0.02), ranged, {0, 0, 0, 0, 0});
  CHECK(near.detect({"Box"}).objects.size() == 1);
  CHECK(far.detect({"Box"}).objects.empty());
}

TEST_CASE("false positives: a searched type with a known id at a random place in the view",
          "[sim]") {
  SimOptions o;
  o.detector.false_positive_rate = 0.3;
  o.seed = 5;
  // Nothing is placed where the camera looks: every detection is a false positive.
  auto elsewhere = box_ahead();
  elsewhere.pose.position = Eigen::Vector3d(-5, 0, 1.41);
  SimRobot sim({elsewhere}, box_type(0.02), o, {0, 0, 0, 0, 0});
  int fp = 0;
  for (int i = 0; i < 2000; ++i) {
    const auto d = sim.detect({"Box"});
    for (const auto& x : d.objects) {
      ++fp;
      CHECK(x.type == "Box");
      CHECK(x.instance_id == "1");
      const Eigen::Vector3d in_view =
          robot::view_pose(robot::RobotDescription::mild(), {0, 0, 0, 0, 0})
              .inverse()
              .transform_point(x.pose.position);
      CHECK(geometry::Frustum{}.contains(in_view, -1e-9));
    }
  }
  CHECK(fp / 2000.0 == Approx(0.3).margin(0.04));
  CHECK(sim.detect({}).objects.empty());  // nothing searched, nothing invented
}

TEST_CASE("motion noise: the robot stops near its goal and says where", "[sim]") {
  SimOptions o;
  o.motion.base_position_noise_m = 0.03;
  o.motion.base_orientation_noise_rad = 0.03;
  o.motion.ptu_noise_rad = 0.01;
  o.seed = 9;
  SimRobot a({}, {}, o, {0, 0, 0, 0, 0});
  SimRobot b({}, {}, o, {0, 0, 0, 0, 0});
  const robot::RobotConfiguration goal{1.0, 0.5, 0.3, 0.1, -0.2};
  double sum2 = 0;
  for (int i = 0; i < 500; ++i) {
    const auto m = a.move_to(goal);
    REQUIRE(m.reached);
    CHECK(b.move_to(goal).configuration.x == m.configuration.x);  // the same seed, the same errors
    CHECK(a.state().configuration.x == m.configuration.x);        // what it says is where it is
    sum2 += std::pow(m.configuration.x - goal.x, 2) + std::pow(m.configuration.y - goal.y, 2);
    CHECK(std::abs(m.configuration.pan - goal.pan) < 0.06);
  }
  CHECK(std::sqrt(sum2 / 1000) == Approx(0.03).epsilon(0.15));
  // Only the head asked to turn: the base stays exactly where it stood.
  auto head_only = a.state().configuration;
  head_only.pan += 0.05;
  const auto turned = a.move_to(head_only).configuration;
  CHECK(turned.x == head_only.x);
  CHECK(turned.theta == head_only.theta);
  CHECK(std::abs(turned.pan - head_only.pan) < 0.06);
}

TEST_CASE("detector and motion settings outside their range are refused by name", "[sim]") {
  DetectorModel d;
  d.false_positive_rate = 1.5;
  try {
    validate(d, "/robot/detector");
    FAIL("accepted");
  } catch (const InvalidArgument& e) {
    CHECK(e.pointer() == "/robot/detector/false_positive_rate");
  }
  d = {};
  d.range_m["a/b"] = -1;
  CHECK_THROWS_WITH(validate(d, "/d"), Catch::Contains("[0, 100]"));
  MotionModel m;
  m.ptu_noise_rad = std::nan("");
  CHECK_THROWS_AS(validate(m, "/m"), InvalidArgument);
  CHECK(detector_preset(DetectorPreset::Perfect).position_noise_m == 0.0);
}
