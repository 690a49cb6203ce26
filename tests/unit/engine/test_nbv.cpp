#include <algorithm>
#include <catch2/catch.hpp>
#include <random>

#include "engine/common/error.hpp"
#include "engine/common/random.hpp"
#include "engine/nbv/candidates.hpp"
#include "engine/nbv/orientation_table.hpp"
#include "engine/nbv/planner.hpp"
#include "engine/nbv/view_rating.hpp"
#include "engine/robot/robot_model.hpp"
#include "engine/scene/object_type.hpp"

using namespace asr;
using namespace asr::nbv;
using geometry::deg_to_rad;
using geometry::Pose;
using robot::RobotConfiguration;

namespace {

// A cluster of `n` predictions of `type` around `centre` whose default lines of sight face
// the direction `facing` (world), σ = 2 cm.
std::vector<NbvPrediction> cluster(const std::string& type, const Eigen::Vector3d& centre,
                                   const Eigen::Vector3d& facing, int n, std::uint64_t seed,
                                   double sigma = 0.02) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, sigma);
  // Object frame: default lines around (0,0,-1); rotate so that -z points along `facing`.
  const Eigen::Quaterniond q =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), facing.normalized());
  std::vector<NbvPrediction> out;
  for (int i = 0; i < n; ++i) {
    NbvPrediction p;
    p.type = type;
    p.instance_id = "";
    p.position = centre + Eigen::Vector3d(g(rng), g(rng), g(rng));
    for (const auto& l : scene::default_lines_of_sight()) {
      p.lines.push_back(q * l);
      p.active.push_back(1);
    }
    out.push_back(std::move(p));
  }
  return out;
}

NbvRequest request_at(const RobotConfiguration& c, std::vector<NbvPrediction> preds) {
  NbvRequest r;
  r.current = c;
  r.predictions = std::move(preds);
  return r;
}

}  // namespace

TEST_CASE("a point index visits exactly the points within the radius, once each",
          "[nbv][property]") {
  // Against a scan of every point: clustered and scattered points (negative coordinates, points
  // on cell borders, duplicates), radii from zero to several cells, an empty index.
  CHECK_FALSE(PointIndex({}, 0.5).any_within(Eigen::Vector3d::Zero(), 10.0));
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    Rng rng(seed);
    const double cell = 0.1 + rng.uniform_real();
    std::vector<Eigen::Vector3d> points;
    const auto n = static_cast<int>(rng.uniform_index(400));
    for (int i = 0; i < n; ++i) {
      const double spread = i % 3 == 0 ? 20.0 : 2.0;
      Eigen::Vector3d p(spread * (rng.uniform_real() - 0.5), spread * (rng.uniform_real() - 0.5),
                        rng.uniform_real());
      if (i % 7 == 0) p.x() = cell * std::round(p.x() / cell);  // on a cell border
      points.push_back(p);
      if (i % 11 == 0) points.push_back(p);  // the same point twice
    }
    const PointIndex index(points, cell);
    for (int q = 0; q < 20; ++q) {
      const Eigen::Vector3d c(12 * (rng.uniform_real() - 0.5), 12 * (rng.uniform_real() - 0.5),
                              rng.uniform_real());
      const double radius = q == 0 ? 0.0 : 4 * cell * rng.uniform_real();
      std::vector<int> expected, visited;
      for (std::size_t i = 0; i < points.size(); ++i)
        if ((points[i] - c).squaredNorm() <= radius * radius)
          expected.push_back(static_cast<int>(i));
      index.within(c, radius, [&](int i) { visited.push_back(i); });
      INFO("seed " << seed << " query " << q);
      CHECK(index.any_within(c, radius) == !expected.empty());
      std::sort(visited.begin(), visited.end());
      CHECK(visited == expected);
    }
  }
}

TEST_CASE("217 of 384 spiral orientations lie within −45°…25° tilt", "[nbv]") {
  const auto q = spiral_orientations(384, deg_to_rad(-45), deg_to_rad(25));
  CHECK(q.size() == 217);
  for (const auto& o : q) {
    const Eigen::Vector3d x = o * Eigen::Vector3d::UnitX();
    CHECK(std::asin(x.z()) >= deg_to_rad(-45) - 1e-9);
    CHECK(std::asin(x.z()) <= deg_to_rad(25) + 1e-9);
    CHECK(std::abs((o * Eigen::Vector3d::UnitY()).z()) < 1e-12);  // no roll
  }
}

TEST_CASE("the orientation table lists every orientation within the cone of a direction",
          "[nbv][property]") {
  // The cube map may list more (the cell's radius), never fewer: a missing one would lose utility.
  Rng rng(3);
  for (double cone_deg : {5.0, 10.0, 25.0}) {
    NbvParameters p;
    p.frustum.fovx_rad = p.frustum.fovy_rad = deg_to_rad(2 * cone_deg);
    const auto table = OrientationTable::shared(p);
    const OrientationTable fresh(
        spiral_orientations(p.orientation_samples, p.robot.tilt_min_rad, p.robot.tilt_max_rad),
        deg_to_rad(cone_deg));
    REQUIRE(table->orientations().size() == 217);
    int inside = 0;
    for (int n = 0; n < 20000; ++n) {
      const double z = 2 * rng.uniform_real() - 1, phi = 2 * geometry::kPi * rng.uniform_real();
      const double rxy = std::sqrt(1 - z * z);
      const Eigen::Vector3d d(rxy * std::cos(phi), rxy * std::sin(phi), z);
      const std::size_t cell = table->direction_cell(d);
      const auto listed = table->within_cone(cell);
      const auto again = fresh.within_cone(fresh.direction_cell(d));
      REQUIRE(std::vector<int>(listed.begin(), listed.end()) ==
              std::vector<int>(again.begin(), again.end()));
      for (std::size_t k = 0; k < table->orientations().size(); ++k) {
        if (geometry::angle_between(table->axis(k), d) >= deg_to_rad(cone_deg)) continue;
        ++inside;
        REQUIRE(std::find(listed.begin(), listed.end(), static_cast<int>(k)) != listed.end());
      }
      CHECK(geometry::angle_between(table->cell_centre(cell), d) <= table->cell_radius());
    }
    CHECK(inside > 1000);
  }
}

TEST_CASE("an orientation table whose lists would be too large lists every orientation instead",
          "[nbv]") {
  // 100,000 samples and a cone of 89°: each cell would list about half of the 56,000
  // orientations within the tilt range (1.5 GB in all).
  const auto orientations = spiral_orientations(100000, deg_to_rad(-45), deg_to_rad(25));
  const OrientationTable wide(orientations, deg_to_rad(89));
  CHECK_FALSE(wide.lists_cells());
  CHECK(wide.bytes() < 8 * orientations.size() * sizeof(Eigen::Quaterniond));
  const auto all = wide.within_cone(wide.direction_cell(Eigen::Vector3d::UnitX()));
  CHECK(all.size() == orientations.size());
  const OrientationTable narrow(orientations, deg_to_rad(10));
  CHECK(narrow.lists_cells());
  CHECK(narrow.within_cone(narrow.direction_cell(Eigen::Vector3d::UnitX())).size() <
        orientations.size() / 20);
}

TEST_CASE("plans share one orientation table per parameter set, and keep a bounded number",
          "[nbv]") {
  NbvParameters p;
  const auto a = OrientationTable::shared(p);
  CHECK(OrientationTable::shared(p) == a);
  NbvParameters q = p;
  q.robot.tilt_max_rad -= 1e-6;  // any difference builds another
  const auto b = OrientationTable::shared(q);
  CHECK(b != a);
  CHECK(b->orientations().size() <= a->orientations().size());
  // Many large tables (as a client varying its parameters asks for): the kept ones stay bounded.
  std::size_t built = 0;
  for (int samples = 20000; samples < 20010; ++samples) {
    q.orientation_samples = samples;
    built += OrientationTable::shared(q)->bytes();
    CHECK(OrientationTable::shared_bytes_kept() <= OrientationTable::kSharedBytes);
  }
  CHECK(built > OrientationTable::kSharedBytes);  // so some were given up
}

TEST_CASE("building an orientation table stops when asked, and a stopped one is not kept",
          "[nbv]") {
  std::stop_source source;
  source.request_stop();
  CHECK_THROWS_AS(
      OrientationTable(spiral_orientations(100000, -0.8, 0.4), 0.17, source.get_token()),
      Cancelled);
  NbvParameters p;
  p.orientation_samples = 99999;  // no plan has built this one
  const std::size_t kept = OrientationTable::shared_bytes_kept();
  CHECK_THROWS_AS(OrientationTable::shared(p, source.get_token()), Cancelled);
  CHECK(OrientationTable::shared_bytes_kept() == kept);
}

TEST_CASE("IK round trip: configuration → view → IK → the same view", "[nbv][robot]") {
  const auto robot = robot::RobotDescription::mild();
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 2000; ++i) {
    RobotConfiguration c{
        3 * u(rng), 3 * u(rng), geometry::kPi * u(rng), robot.pan_max_rad * u(rng),
        robot.tilt_min_rad + (robot.tilt_max_rad - robot.tilt_min_rad) * (0.5 + 0.5 * u(rng))};
    const Pose view = robot::view_pose(robot, c);
    RobotConfiguration from{3 * u(rng), 3 * u(rng), geometry::kPi * u(rng), 0, 0};
    const auto ik = robot::inverse_kinematics(robot, view, from);
    REQUIRE(ik);
    CHECK(ik->pan >= robot.pan_min_rad - 1e-12);
    CHECK(ik->pan <= robot.pan_max_rad + 1e-12);
    const Pose back = robot::view_pose(robot, *ik);
    CHECK((back.position - view.position).norm() < 1e-3);
    CHECK(geometry::angular_distance(back.orientation, view.orientation) < deg_to_rad(0.1));
  }
  // A view tilted beyond the limits is unreachable.
  const Pose down(Eigen::Vector3d(0, 0, 1.41),
                  Eigen::Quaterniond(Eigen::AngleAxisd(deg_to_rad(60), Eigen::Vector3d::UnitY())));
  CHECK_FALSE(robot::inverse_kinematics(robot, down, {}));
}

namespace {
// A head whose camera sits off the axes (the MILD's sits on them: the base stands under it).
robot::RobotDescription off_axis_head() {
  auto robot = robot::RobotDescription::mild();
  robot.camera_forward_m = 0.12;
  robot.camera_up_m = 0.07;
  robot.pan_axis_offset_m = Eigen::Vector2d(0.05, -0.011);
  return robot;
}
}  // namespace

TEST_CASE("IK puts the base no farther from the view than max_base_distance_from_view",
          "[nbv][robot][property]") {
  const auto robot = off_axis_head();
  const double bound = robot::max_base_distance_from_view(robot);
  CHECK(robot::max_base_distance_from_view(robot::RobotDescription::mild()) < 0.01);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  double farthest = 0.0;
  int reached = 0;
  for (int i = 0; i < 5000; ++i) {  // the planner's views: at head height, no roll
    const double yaw = geometry::kPi * u(rng), pitch = geometry::kPi / 2 * u(rng);
    const Pose view(Eigen::Vector3d(3 * u(rng), 3 * u(rng), robot.head_height_m),
                    Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                       Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY())));
    RobotConfiguration from{3 * u(rng), 3 * u(rng), geometry::kPi * u(rng), 0, 0};
    const auto ik = robot::inverse_kinematics(robot, view, from);
    if (!ik) continue;
    ++reached;
    const double dist = std::hypot(ik->x - view.position.x(), ik->y - view.position.y());
    CHECK(dist <= bound + 1e-9);
    farthest = std::max(farthest, dist);
  }
  CHECK(reached > 1000);
  CHECK(farthest > 0.8 * bound);  // a bound, not a wild overestimate
}

TEST_CASE("aiming the head points the view axis at the target, the base where it stands",
          "[nbv][robot][property]") {
  const auto off_axis = off_axis_head();
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const auto& robot : {robot::RobotDescription::mild(), off_axis}) {
    int aimed = 0, refused = 0;
    for (int i = 0; i < 3000; ++i) {
      const RobotConfiguration base{3 * u(rng), 3 * u(rng), geometry::kPi * u(rng), 0.3 * u(rng),
                                    0};
      // Around the head's reach: azimuth within ±34° of the base's heading, elevation ±46°, 1–3 m.
      const double az = base.theta + 0.6 * u(rng), el = 0.8 * u(rng), dist = 2.0 + u(rng);
      const Eigen::Vector3d target =
          Eigen::Vector3d(base.x, base.y, robot.head_height_m) +
          dist * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                 std::sin(el));
      const auto c = robot::aim_head(robot, base, target);
      if (!c) {  // only a target near or beyond the limits (the offsets move the camera a little)
        ++refused;
        const double pan = geometry::wrap_angle(az - base.theta);
        CHECK((pan < robot.pan_min_rad + 0.15 || pan > robot.pan_max_rad - 0.15 ||
               el < robot.tilt_min_rad + 0.15 || el > robot.tilt_max_rad - 0.15));
        continue;
      }
      const Pose v = robot::view_pose(robot, *c);
      const double off =
          geometry::angle_between(v.orientation * Eigen::Vector3d::UnitX(), target - v.position);
      ++aimed;
      CHECK(off < 1e-6);
      CHECK(c->x == base.x);
      CHECK(c->y == base.y);
      CHECK(c->theta == base.theta);
    }
    CHECK(aimed > 800);
    CHECK(refused > 800);
  }
}

TEST_CASE("IK picks the fastest base yaw: no pan value on a 0.1° grid turns less", "[nbv][robot]") {
  const auto robot = robot::RobotDescription::mild();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 200; ++i) {
    RobotConfiguration target{3 * u(rng), 3 * u(rng), geometry::kPi * u(rng), 0.3 * u(rng),
                              0.2 * u(rng)};
    const Pose view = robot::view_pose(robot, target);
    RobotConfiguration from{3 * u(rng), 3 * u(rng), geometry::kPi * u(rng), 0, 0};
    const auto ik = robot::inverse_kinematics(robot, view, from);
    REQUIRE(ik);
    const double chosen = robot::base_rotation_angle(from, *ik);
    const Eigen::Vector3d v = view.orientation * Eigen::Vector3d::UnitX();
    const double az = std::atan2(v.y(), v.x());
    for (double pan = robot.pan_min_rad; pan <= robot.pan_max_rad; pan += deg_to_rad(0.1)) {
      RobotConfiguration alt = *ik;
      alt.theta = geometry::wrap_angle(az - pan);
      CHECK(robot::base_rotation_angle(from, alt) >= chosen - 1e-9);
    }
  }
}

TEST_CASE("exact object-set choice equals brute force", "[nbv][property]") {
  NbvParameters p;
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 10000; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 10);
    std::vector<std::string> types;
    std::vector<double> util, tau;
    double total = 0;
    for (int i = 0; i < n; ++i) {
      types.push_back("t" + std::to_string(i));
      util.push_back(u(rng) < 0.2 ? 0.0 : 5 * u(rng));
      tau.push_back(0.5 + 5 * u(rng));
      total += util.back();
    }
    if (total <= 0) continue;
    const double u_max = total * (1 + u(rng));
    const double movement = 150 * u(rng);
    const auto exact = choose_object_set(types, util, tau, u_max, movement, p);
    const auto brute = choose_object_set_brute_force(types, util, tau, u_max, movement, p);
    REQUIRE(!exact.chosen.empty());
    CHECK(std::abs(exact.rating - brute.rating) <= 1e-12);
    CHECK(exact.rating >= 0.0);
    CHECK(exact.rating <= 1.0);
  }
}

TEST_CASE("one tight cluster 2 m ahead: the view sees it and searches its type", "[nbv]") {
  const RobotConfiguration start{0, 0, 0, 0, 0};
  const Eigen::Vector3d centre(2.0, 0.0, 0.75);
  auto req = request_at(start, cluster("Cup", centre, Eigen::Vector3d(-1, 0, 0.3), 40, 1));
  const auto res = plan(req);
  REQUIRE(res.found());
  CHECK(res.object_types == std::vector<std::string>{"Cup"});
  CHECK(res.utility >= 0.1);
  CHECK(res.rating > 0.0);
  CHECK(res.rating <= 1.0);
  const auto& robot = req.parameters.robot;
  CHECK(res.configuration.pan >= robot.pan_min_rad - 1e-12);
  CHECK(res.configuration.pan <= robot.pan_max_rad + 1e-12);
  CHECK(res.configuration.tilt >= robot.tilt_min_rad - 1e-12);
  CHECK(res.configuration.tilt <= robot.tilt_max_rad + 1e-12);
  // The stereo frustum (both cameras) contains the cluster centre.
  const Pose left = robot::left_camera_pose(robot, res.view),
             right = robot::right_camera_pose(robot, res.view);
  CHECK(req.parameters.frustum.contains(left.inverse().transform_point(centre)));
  CHECK(req.parameters.frustum.contains(right.inverse().transform_point(centre)));
  // Deterministic.
  const auto again = plan(req);
  CHECK(again.view.is_approx(res.view, 0.0, 0.0));
  CHECK(again.rating == res.rating);
}

TEST_CASE("two clusters: the nearer wins unless the farther has much more utility", "[nbv]") {
  const RobotConfiguration start{0, 0, 0, 0, 0};
  const Eigen::Vector3d near(1.8, 0.5, 0.75), far(-3.5, 2.5, 0.75);
  auto preds = cluster("Cup", near, Eigen::Vector3d(-1, -0.3, 0.3), 10, 2);
  auto far_preds = cluster("Plate", far, Eigen::Vector3d(1, -0.5, 0.3), 10, 3);
  preds.insert(preds.end(), far_preds.begin(), far_preds.end());
  const auto res = plan(request_at(start, preds));
  REQUIRE(res.found());
  CHECK(res.object_types == std::vector<std::string>{"Cup"});
  // Far cluster much denser (utility sums over its predictions).
  // A farther (but not far: driving 4 m costs more than any utility gain with σ = 2 m) and
  // much denser cluster behind the robot against two near predictions.
  const Eigen::Vector3d behind(-2.6, 0.8, 0.75);
  auto preds2 = cluster("Cup", near, Eigen::Vector3d(-1, -0.3, 0.3), 1, 4);
  auto dense = cluster("Plate", behind, Eigen::Vector3d(1, -0.3, 0.3), 400, 5);
  preds2.insert(preds2.end(), dense.begin(), dense.end());
  const auto res2 = plan(request_at(start, preds2));
  REQUIRE(res2.found());
  CHECK(res2.object_types == std::vector<std::string>{"Plate"});
}

TEST_CASE("invalidation: exactly the lines in the frustum within 45°, of the searched types",
          "[nbv]") {
  NbvParameters p;
  const Pose view(Eigen::Vector3d(0, 0, 1.41),
                  Eigen::Quaterniond(Eigen::AngleAxisd(deg_to_rad(30), Eigen::Vector3d::UnitY())));
  const Eigen::Vector3d inside = view.transform_point(Eigen::Vector3d(0.9, 0, 0));
  const Eigen::Vector3d outside = view.transform_point(Eigen::Vector3d(2.5, 0, 0));
  auto preds = cluster("Cup", inside, view.position - inside, 1, 1, 0.0);
  auto other = cluster("Plate", inside, view.position - inside, 1, 1, 0.0);
  auto far = cluster("Cup", outside, view.position - outside, 1, 1, 0.0);
  preds.insert(preds.end(), other.begin(), other.end());
  preds.insert(preds.end(), far.begin(), far.end());
  // Expected: lines of the Cup inside within 45° of the direction to the camera.
  int expected = 0;
  for (const auto& l : preds[0].lines)
    expected += geometry::angle_between(view.position - inside, l) < p.update_angle_rad;
  CHECK(expected > 0);
  const int n = invalidate(preds, view, {"Cup"}, p);
  CHECK(n == expected);
  CHECK(std::all_of(preds[1].active.begin(), preds[1].active.end(),
                    [](char a) { return a; }));  // other type
  CHECK(std::all_of(preds[2].active.begin(), preds[2].active.end(),
                    [](char a) { return a; }));     // outside
  CHECK(invalidate(preds, view, {"Cup"}, p) == 0);  // a repeat deactivates nothing
}

TEST_CASE("NBV after invalidating its own view moves on, and eventually finds nothing", "[nbv]") {
  const RobotConfiguration start{0, 0, 0, 0, 0};
  auto req = request_at(start, cluster("Cup", Eigen::Vector3d(2.0, 0.2, 0.8),
                                       Eigen::Vector3d(-1, 0, 0.2), 20, 9, 0.05));
  std::vector<Pose> views;
  bool ended = false;
  for (int round = 0; round < 60 && !ended; ++round) {
    const auto res = plan(req);
    if (!res.found()) {
      ended = true;
      break;
    }
    for (const auto& v : views) CHECK_FALSE(v.is_approx(res.view, 1e-9, 1e-9));
    views.push_back(res.view);
    const int n = invalidate(req.predictions, res.view, res.object_types, req.parameters);
    if (n == 0) ended = true;
  }
  CHECK(ended);
  CHECK(views.size() >= 1);
}

TEST_CASE("NBV rejects bad input", "[nbv]") {
  NbvRequest req = request_at({}, {});
  CHECK_THROWS_AS(plan(req), InvalidArgument);
  req = request_at({}, cluster("Cup", Eigen::Vector3d(2, 0, 0.8), Eigen::Vector3d(-1, 0, 0), 3, 1));
  req.parameters.robot.tilt_min_rad = deg_to_rad(30);
  req.parameters.robot.tilt_max_rad = deg_to_rad(-30);
  CHECK_THROWS_AS(plan(req), InvalidArgument);
  req.parameters = {};
  req.parameters.frustum.fovx_rad = 0;
  CHECK_THROWS_AS(plan(req), InvalidArgument);
}

TEST_CASE("NBV results do not depend on the thread count", "[nbv]") {
  auto preds =
      cluster("Cup", Eigen::Vector3d(2.0, 0.5, 0.8), Eigen::Vector3d(-1, -0.2, 0.3), 60, 11, 0.1);
  auto more =
      cluster("Plate", Eigen::Vector3d(1.0, -2.0, 0.7), Eigen::Vector3d(-0.3, 1, 0.3), 60, 12, 0.1);
  preds.insert(preds.end(), more.begin(), more.end());
  NbvRequest one = request_at({0.2, 0.1, 0.3, 0, 0}, preds);
  NbvRequest three = one;
  ThreadPool pool(3);
  three.executor = &pool;
  const auto a = plan(one), b = plan(three);
  REQUIRE(a.found());
  CHECK(b.found());
  CHECK(a.view.is_approx(b.view, 0.0, 0.0));
  CHECK(a.rating == b.rating);
  CHECK(a.object_types == b.object_types);
  CHECK(a.candidates_evaluated == b.candidates_evaluated);
}

TEST_CASE("a plan over the request's predictions as given equals one over a copy it changed",
          "[nbv]") {
  // Without used views and with nothing to drop, the planner reads the request's predictions in
  // place; otherwise it plans over its own copy. Both must give the same plan.
  auto preds =
      cluster("Cup", Eigen::Vector3d(2.0, 0.5, 0.8), Eigen::Vector3d(-1, -0.2, 0.3), 60, 21, 0.1);
  auto more =
      cluster("Plate", Eigen::Vector3d(1.0, -2.0, 0.7), Eigen::Vector3d(-0.3, 1, 0.3), 60, 22, 0.1);
  preds.insert(preds.end(), more.begin(), more.end());
  const NbvRequest in_place = request_at({0.2, 0.1, 0.3, 0, 0}, preds);
  // A prediction without lines is dropped, and a view far off (facing away) invalidates nothing.
  NbvRequest copied = in_place;
  NbvPrediction lineless = preds.front();
  lineless.lines.clear();
  lineless.active.clear();
  copied.predictions.insert(copied.predictions.begin() + 7, lineless);
  copied.used_views.push_back(
      {Pose(Eigen::Vector3d(-30, -30, 1.3), Eigen::Quaterniond::Identity()), {"Cup", "Plate"}});
  const auto a = plan(in_place), b = plan(copied);
  REQUIRE(a.found());
  CHECK(b.found());
  CHECK(a.predictions_used == preds.size());
  CHECK(b.predictions_used == preds.size());
  CHECK(a.view.is_approx(b.view, 0.0, 0.0));
  CHECK(a.rating == b.rating);
  CHECK(a.object_types == b.object_types);
  CHECK(a.candidates_evaluated == b.candidates_evaluated);
}

TEST_CASE("frustum room with a box is ≥ 0 exactly when all eight corners are inside",
          "[nbv][property]") {
  // The plane-support test against the plain corner test, on random boxes near the borders.
  const Frustum f;
  const FrustumPlanes planes(f);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> depth(0.2, 1.8), side(-0.5, 0.5), half(0.0, 0.2),
      angle(-3.2, 3.2);
  int inside = 0, outside = 0;
  for (int n = 0; n < 20000; ++n) {
    const Eigen::Vector3d c(depth(rng), side(rng), side(rng) * 0.6);
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Eigen::Vector3d h(half(rng), half(rng), half(rng));
    const Eigen::Matrix3d B = R * h.asDiagonal();
    bool corners = true;
    for (double sx : {-1.0, 1.0})
      for (double sy : {-1.0, 1.0})
        for (double sz : {-1.0, 1.0})
          corners = corners && f.contains(c + B * Eigen::Vector3d(sx, sy, sz));
    const double room = planes.room(c, B);
    if (std::abs(room) < 1e-12) continue;  // on a border: either answer is right
    CHECK((room >= 0) == corners);
    (corners ? inside : outside) += 1;
    // Without a box it is the point test, and the point formula is the box one with no extent.
    CHECK((planes.room(c) >= 0) == f.contains(c));
    CHECK(planes.room(c) == Approx(planes.room(c, Eigen::Matrix3d::Zero())).margin(1e-12));
  }
  CHECK(inside > 500);
  CHECK(outside > 500);
}

TEST_CASE("the stereo test of a point equals the test of each camera's frustum",
          "[nbv][property]") {
  // Points near every border of both cameras' frusta (the baseline of the MILD and a wide one).
  const Frustum f;
  const FrustumPlanes planes(f);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> depth(0.3, 1.6), side(-0.6, 0.6);
  std::size_t seen[4] = {0, 0, 0, 0}, total = 0;
  for (double half_baseline : {0.0, 0.085, 0.3}) {
    for (int n = 0; n < 20000; ++n) {
      const Eigen::Vector3d x(depth(rng), side(rng), side(rng) * 0.5);
      const Eigen::Vector3d b(0, half_baseline, 0);
      const bool left = planes.room(x - b) >= 0, right = planes.room(x + b) >= 0;
      int m = 0;
      for (FrustumMode mode :
           {FrustumMode::Intersection, FrustumMode::Left, FrustumMode::Right, FrustumMode::Union}) {
        const bool fast = planes.stereo_contains(x, half_baseline, mode);
        CHECK(fast == seen_by(mode, left, right));
        seen[m++] += fast;
      }
      ++total;
    }
  }
  // Every mode answers both ways, and the modes differ (union ⊋ one camera ⊋ intersection).
  for (std::size_t m = 0; m < 4; ++m) {
    CHECK(seen[m] > total / 20);
    CHECK(seen[m] < total);
  }
  CHECK(seen[0] < seen[1]);
  CHECK(seen[1] < seen[3]);
}

TEST_CASE("a prediction with its box counts as seen only where the whole box fits", "[nbv]") {
  // A 30 cm plate on a table 1.4 m ahead of a robot at the origin: centred it is seen; shifted
  // sideways until its centre is just inside the frustum, the point test still sees it, the box
  // test no longer does.
  NbvParameters p;
  const Pose view = robot::view_pose(p.robot, RobotConfiguration{0, 0, 0, 0, deg_to_rad(-25)});
  const std::vector<Eigen::Vector3d> lines = {Eigen::Vector3d(-1, 0, 1).normalized()};
  scene::OrientedBox plate;
  plate.half_axes = Eigen::Vector3d(0.15, 0.15, 0.02).asDiagonal();
  const Eigen::Vector3d ahead = view.transform_point(Eigen::Vector3d(1.0, 0, 0));
  auto seen = [&](const Eigen::Vector3d& at, const scene::OrientedBox* box) {
    auto preds = std::vector<NbvPrediction>{
        make_prediction("Plate", "", Pose(at, Eigen::Quaterniond::Identity()), lines, box)};
    return invalidate(preds, view, {"Plate"}, p) > 0;
  };
  CHECK(seen(ahead, &plate));
  CHECK(seen(ahead, nullptr));
  const Eigen::Vector3d left_edge =
      view.transform_point(Eigen::Vector3d(1.0, 1.0 * std::tan(p.frustum.fovx_rad / 2) - 0.12, 0));
  CHECK(seen(left_edge, nullptr));
  CHECK_FALSE(seen(left_edge, &plate));
}

namespace {
// A random cloud around `camera`: 3 types, 1–6 lines each (some inactive; every other one's in
// a narrow cone), every third with a box of up to 10 cm half-edges.
std::vector<NbvPrediction> random_cloud(Rng& rng, const Eigen::Vector3d& camera, int n) {
  const auto u = [&rng](double lo, double hi) { return lo + (hi - lo) * rng.uniform_real(); };
  const auto unit = [&u] { return Eigen::Vector3d(u(-1, 1), u(-1, 1), u(-1, 1)).normalized(); };
  std::vector<NbvPrediction> out;
  for (int i = 0; i < n; ++i) {
    NbvPrediction p;
    p.type = std::string("T") + std::to_string(rng.uniform_index(3));
    p.position = camera + unit() * u(0.2, 3.0);
    const int lines = 1 + static_cast<int>(rng.uniform_index(6));
    // Every other prediction's lines within a cone of up to 40° (an object seen from one side),
    // the rest in any direction.
    const Eigen::Vector3d axis = unit();
    const double spread = i % 2 == 0 ? u(0.0, 0.7) : 4.0;
    for (int l = 0; l < lines; ++l) {
      Eigen::Vector3d line = unit();
      if (spread < 4.0) line = (axis + std::tan(spread) * u(0, 1) * line).normalized();
      p.lines.push_back(line);
      p.active.push_back(rng.uniform_index(4) == 0 ? 0 : 1);
    }
    if (i % 3 == 0) {
      p.box_offset = unit() * u(0, 0.05);
      const Eigen::Matrix3d R = Eigen::Quaterniond(u(-1, 1), u(-1, 1), u(-1, 1), u(-1, 1))
                                    .normalized()
                                    .toRotationMatrix();
      p.box_half_axes = R * Eigen::Vector3d(u(0, 0.1), u(0, 0.1), u(0, 0.1)).asDiagonal();
    }
    out.push_back(std::move(p));
  }
  return out;
}

// Rating parameters of a property test: a random normal angle and field of view (a wide one if
// asked), the frustum mode given.
NbvParameters random_rating_parameters(Rng& rng, FrustumMode mode, bool wide) {
  NbvParameters p;
  p.frustum_mode = mode;
  p.normal_angle_rad = deg_to_rad(30 + 30 * rng.uniform_real());
  p.frustum.fovx_rad = deg_to_rad(25 + 30 * rng.uniform_real());
  if (wide) {
    p.frustum.fovy_rad = deg_to_rad(80 + 60 * rng.uniform_real());
    p.frustum.fovx_rad = p.frustum.fovy_rad + deg_to_rad(10);
  }
  return p;
}

// A rater of a random cloud of n predictions around the origin at head height, with random
// rating parameters (by the seed: the frustum mode, every fifth a wide field of view).
struct RandomRater {
  RandomRater(Rng& rng, std::uint64_t seed, int n)
      : p(random_rating_parameters(rng, kModes[seed % 4], seed % 5 == 0)),
        cloud(with_types(random_cloud(rng, Eigen::Vector3d(0, 0, p.robot.head_height_m), n))),
        rater(cloud, OrientationTable::shared(p), p) {}
  static constexpr FrustumMode kModes[] = {FrustumMode::Intersection, FrustumMode::Left,
                                           FrustumMode::Right, FrustumMode::Union};
  const NbvParameters p;
  const TypedPredictions cloud;
  const ViewRater rater;
};

// f(rng, rater) for the RandomRater of n predictions of each seed from 1 to `seeds`.
template <class F>
void for_random_raters(std::uint64_t seeds, int n, F&& f) {
  for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
    Rng rng(seed);
    const RandomRater random(rng, seed, n);
    INFO("seed " << seed);
    f(rng, random.rater);
  }
}
}  // namespace

TEST_CASE("the planner's fast rating of a position equals utility() of each of its views",
          "[nbv][property]") {
  const FrustumMode modes[] = {FrustumMode::Intersection, FrustumMode::Left, FrustumMode::Right,
                               FrustumMode::Union};
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    Rng rng(seed);
    // Every third with a wide field of view: views see predictions well beyond fcp + B.
    NbvParameters p = random_rating_parameters(rng, modes[seed % 4], seed % 3 == 0);
    const Eigen::Vector2d xy(rng.uniform_real(), rng.uniform_real());
    const Eigen::Vector3d camera(xy.x(), xy.y(), p.robot.head_height_m);
    const TypedPredictions cloud = with_types(random_cloud(rng, camera, 60));
    p.orientation_samples = 384;
    const ViewRater rater(cloud, OrientationTable::shared(p), p);
    PositionRating rating;
    ViewRater::Scratch scratch;
    rater.rate_position(xy, rating, scratch);
    std::vector<Candidate> fast;
    for (std::size_t k = 0; k < rating.size(); ++k) fast.push_back(rater.candidate(rating, k));
    std::map<int, const Candidate*> by_orientation;
    for (const auto& c : fast) by_orientation[c.orientation] = &c;
    int rated = 0;
    for (std::size_t k = 0; k < rater.orientations().size(); ++k) {
      // The plain sum over every prediction, without the index or the direction table.
      const ViewGeometry g = view_geometry(Pose(camera, rater.orientations()[k]), p);
      std::vector<double> plain(cloud.types.size(), 0.0);
      for (std::size_t i = 0; i < cloud.predictions().size(); ++i)
        plain[cloud.type_of[i]] += utility(g, cloud.predictions()[i], p);
      const auto it = by_orientation.find(static_cast<int>(k));
      for (std::size_t t = 0; t < plain.size(); ++t) {
        const double f = it == by_orientation.end() ? 0.0 : it->second->utility[t];
        CHECK(f == Approx(plain[t]).margin(1e-9));
      }
      rated += it != by_orientation.end() ? 1 : 0;
    }
    CHECK(rated > 0);  // the cloud surrounds the camera: some views see something
  }
}

TEST_CASE("the planner's reward of a candidate equals reward() of its object set by brute force",
          "[nbv][property]") {
  // The planner's choice for its best view, replayed: the same utilities, costs and U_max give
  // the same rating as the best subset found by trying every one.
  Rng rng(7);
  auto preds = random_cloud(rng, Eigen::Vector3d(2.0, 0.5, 1.2), 80);
  NbvRequest req = request_at({0.2, 0.1, 0.3, 0, 0}, preds);
  req.parameters.detection_seconds = {{"T0", 1.0}, {"T1", 4.0}, {"T2", 2.5}};
  const auto res = plan(req);
  REQUIRE(res.found());
  const TypedPredictions cloud = with_types(preds);
  const ViewRater rater(cloud, OrientationTable::shared(req.parameters), req.parameters);
  const Candidate c = rater.rate_view(res.view.position.head<2>(), res.view.orientation);
  std::vector<double> tau;
  for (const auto& t : cloud.types) tau.push_back(req.parameters.detection_seconds.at(t));
  const auto& p = req.parameters;
  const double movement =
      p.w_base * res.costs.base_translation + res.costs.ptu + p.w_rot * res.costs.base_rotation;
  const auto brute =
      choose_object_set_brute_force(cloud.types, c.utility, tau, res.utility_max, movement, p);
  CHECK(brute.rating == Approx(res.rating).epsilon(1e-12));
  std::vector<std::string> chosen;
  for (auto i : brute.chosen) chosen.push_back(cloud.types[i]);
  CHECK(chosen == res.object_types);
}

TEST_CASE("a planning call that finds no view says why, as a status", "[nbv]") {
  const RobotConfiguration start{0, 0, 0, 0, 0};
  const auto preds =
      cluster("Cup", Eigen::Vector3d(2.0, 0.2, 0.8), Eigen::Vector3d(-1, 0, 0.2), 20, 9, 0.05);
  SECTION("found") {
    const auto res = plan(request_at(start, preds));
    CHECK(res.status == NbvStatus::Found);
    CHECK(res.found());
  }
  SECTION("every line of sight deactivated") {
    auto req = request_at(start, preds);
    for (auto& p : req.predictions) std::fill(p.active.begin(), p.active.end(), 0);
    const auto res = plan(req);
    CHECK(res.status == NbvStatus::NoActivePredictions);
    CHECK_FALSE(res.found());
  }
  SECTION("a tilt range no orientation fits") {
    auto req = request_at(start, preds);
    req.parameters.orientation_samples = 8;
    req.parameters.robot.tilt_min_rad = deg_to_rad(-0.1);
    req.parameters.robot.tilt_max_rad = deg_to_rad(0.1);
    CHECK(plan(req).status == NbvStatus::NoOrientationWithinTiltLimits);
  }
  SECTION("a minimum utility above the best view's") {
    auto req = request_at(start, preds);
    req.parameters.min_utility = 1e9;
    const auto res = plan(req);
    CHECK(res.status == NbvStatus::UtilityBelowMinimum);
    CHECK_FALSE(res.found());
  }
  for (NbvStatus s : {NbvStatus::Found, NbvStatus::NoReachableView, NbvStatus::UtilityBelowMinimum})
    CHECK(kNbvStatusNames.parse(kNbvStatusNames.name(s)) == s);
}

namespace {

// A random cloud: 1–4 clusters of 1–3 types at random places around the robot, each with random
// facing, spread and size; some lines invalidated by an earlier view.
NbvRequest random_request(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_int_distribution<int> clusters(1, 4), size(1, 80);
  const char* types[] = {"Cup", "Plate", "Smacks"};
  std::vector<NbvPrediction> preds;
  const int k = clusters(rng);
  for (int c = 0; c < k; ++c) {
    auto more = cluster(types[static_cast<std::size_t>(c) % 3],
                        Eigen::Vector3d(3 * u(rng), 3 * u(rng), 0.8 + 0.4 * u(rng)),
                        Eigen::Vector3d(u(rng), u(rng), 0.5 * u(rng)), size(rng), rng(),
                        0.02 + 0.2 * (0.5 + 0.5 * u(rng)));
    preds.insert(preds.end(), more.begin(), more.end());
  }
  NbvRequest r = request_at({u(rng), u(rng), geometry::kPi * u(rng), 0, 0}, std::move(preds));
  if (u(rng) > 0)
    r.used_views.push_back({robot::view_pose(r.parameters.robot, r.current), {"Cup"}});
  r.parameters.hex_radius_m = 0.3;  // fewer positions: many requests
  r.parameters.orientation_samples = 128;
  return r;
}

}  // namespace

TEST_CASE("the bounded search finds what rating every candidate finds", "[nbv][property]") {
  std::mt19937_64 rng(2028);
  int found = 0;
  for (int i = 0; i < 150; ++i) {
    NbvRequest bounded = random_request(rng);
    bounded.parameters.frustum_mode = static_cast<FrustumMode>(i % 4);
    if (i % 5 == 0)  // an extra view counts towards U_max and is rated alongside
      bounded.extra_views.push_back(
          Pose(Eigen::Vector3d(0.5, 0.0, bounded.parameters.robot.head_height_m),
               Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d::UnitZ()))));
    NbvRequest exhaustive = bounded;
    exhaustive.exhaustive = true;
    const auto a = plan(bounded), b = plan(exhaustive);
    INFO("request " << i);
    REQUIRE(a.status == b.status);
    CHECK(a.extra_ratings == b.extra_ratings);
    CHECK(a.iterations == b.iterations);
    CHECK(a.candidates_evaluated <= b.candidates_evaluated);
    if (!a.found()) continue;
    ++found;
    CHECK(a.view.is_approx(b.view, 0.0, 0.0));
    CHECK(a.rating == b.rating);
    CHECK(a.utility == b.utility);
    CHECK(a.utility_max == b.utility_max);
    CHECK(a.object_types == b.object_types);
  }
  CHECK(found > 75);
}

TEST_CASE("a table of one, two or three orientations plans as the exhaustive search does",
          "[nbv]") {
  // As few orientations as a request may ask for (orientation_samples ≥ 1): every position's
  // rating then has no more orientations than the ones rated one by one.
  const auto preds =
      cluster("Cup", Eigen::Vector3d(1.2, 0.4, 1.1), Eigen::Vector3d(-1, -0.3, 0), 60, 5, 0.05);
  for (int samples = 1; samples <= 3; ++samples) {
    INFO(samples << " samples");
    NbvRequest bounded = request_at({0.2, 0.1, 0.3, 0, 0}, preds);
    bounded.parameters.orientation_samples = samples;
    bounded.parameters.robot.tilt_min_rad = deg_to_rad(-80);
    bounded.parameters.robot.tilt_max_rad = deg_to_rad(80);
    NbvRequest all = bounded;
    all.exhaustive = true;
    const NbvResult a = plan(bounded), b = plan(all);
    CHECK(a.status == b.status);
    CHECK(a.rating == b.rating);
    CHECK(a.view.is_approx(b.view, 0.0, 0.0));
  }
}

TEST_CASE("the bounded refinement rates no more views than one exhaustive step at its finest grid",
          "[nbv]") {
  // Two clusters 1.5 m and 3 m from the robot; the default 0.15 m grid halved down to 0.01875 m.
  auto preds =
      cluster("Cup", Eigen::Vector3d(1.5, 0.5, 0.8), Eigen::Vector3d(-1, -0.2, 0.3), 200, 21, 0.1);
  auto more = cluster("Plate", Eigen::Vector3d(1.0, -3.0, 0.7), Eigen::Vector3d(-0.3, 1, 0.3), 200,
                      22, 0.1);
  preds.insert(preds.end(), more.begin(), more.end());
  NbvRequest refined = request_at({0.2, 0.1, 0.3, 0, 0}, preds);
  const auto a = plan(refined);
  REQUIRE(a.found());
  REQUIRE(a.iterations >= 3);
  double finest = refined.parameters.hex_radius_m;
  for (int s = 1; s < a.iterations; ++s) finest /= 2;
  NbvRequest one_step = refined;
  one_step.exhaustive = true;
  one_step.parameters.hex_radius_m = finest;
  one_step.parameters.min_hex_radius_m = std::min(finest, one_step.parameters.min_hex_radius_m);
  one_step.parameters.max_iterations = 1;
  const auto b = plan(one_step);
  REQUIRE(b.found());
  INFO("refinement " << a.candidates_evaluated << " views, one step at " << finest << " m "
                     << b.candidates_evaluated);
  CHECK(a.candidates_evaluated <= b.candidates_evaluated);
  // And the bounds skip work: fewer views than the same refinement rating every position.
  NbvRequest all = refined;
  all.exhaustive = true;
  const auto c = plan(all);
  CHECK(c.view.is_approx(a.view, 0.0, 0.0));
  CHECK(a.candidates_evaluated < c.candidates_evaluated);
}

TEST_CASE("a few orientations rated or bounded one by one give the sums of the pass over all",
          "[nbv][property]") {
  // ViewRater takes up to kFewOrientations orientations of a position one by one, each from the
  // predictions (or groups) near its own view; the sums must be those of one pass over all.
  int rated = 0, bounded = 0;
  for_random_raters(30, 300, [&](Rng& rng, const ViewRater& rater) {
    const std::size_t all = rater.orientations().size();
    REQUIRE(all > 10);
    ViewRater::Scratch scratch, few, many;
    PositionRating rating, picked;
    for (int n = 0; n < 10; ++n) {
      const Eigen::Vector2d xy(2 * rng.uniform_real() - 1, 2 * rng.uniform_real() - 1);
      INFO("position " << xy.transpose());
      rater.rate_position(xy, rating, scratch);
      if (rating.size() < 2) continue;
      // One orientation with a utility, two, and one with one picked at random.
      const auto seen = [&] {
        return static_cast<std::size_t>(rating.orientations[rng.uniform_index(rating.size())]);
      };
      const std::size_t a = seen(), b = seen(), r = rng.uniform_index(all);
      for (const auto& picks : {std::vector<std::size_t>{a}, std::vector<std::size_t>{a, b},
                                std::vector<std::size_t>{a, r}}) {
        std::vector<char> live(all, 0);
        for (std::size_t k : picks) live[k] = 1;
        rater.rate_position(xy, picked, few, &live);
        std::size_t next = 0;
        for (std::size_t k = 0; k < rating.size(); ++k) {
          if (!live[static_cast<std::size_t>(rating.orientations[k])]) continue;
          REQUIRE(next < picked.size());
          CHECK(picked.orientations[next] == rating.orientations[k]);
          CHECK(picked.totals[next] == rating.totals[k]);  // bit for bit
          for (std::size_t t = 0; t < rating.types; ++t)
            CHECK(picked.utilities[next * picked.types + t] ==
                  rating.utilities[k * rating.types + t]);
          ++next;
        }
        CHECK(next == picked.size());  // and nothing an orientation does not see
        ++rated;
      }
      // The fine bounds of the two orientations with the best coarse bounds: alone, and among
      // the best ten (one pass over all groups).
      rater.orientation_bound(xy, few);
      rater.orientation_bound(xy, many);
      const std::vector<double> coarse = few.bound;
      std::vector<double> sorted = coarse;
      std::sort(sorted.begin(), sorted.end(), std::greater<>());
      rater.tighten_bound(xy, few, sorted[2]);
      rater.tighten_bound(xy, many, sorted[10]);
      for (std::size_t k = 0; k < all; ++k) {
        if (!(coarse[k] > sorted[2])) continue;
        CHECK(few.fine[k] == many.fine[k]);
        CHECK(few.bound[k] == many.bound[k]);
        ++bounded;
      }
    }
  });
  CHECK(rated > 300);
  CHECK(bounded > 200);
}

TEST_CASE("a position's orientation bounds are at least the utility of each of its views",
          "[nbv][property]") {
  int tight = 0, positions = 0;
  for_random_raters(40, 200, [&](Rng& rng, const ViewRater& rater) {
    ViewRater::Scratch scratch;
    PositionRating rating;
    for (int n = 0; n < 10; ++n) {  // camera positions near and inside the cloud
      const Eigen::Vector2d xy(2 * rng.uniform_real() - 1, 2 * rng.uniform_real() - 1);
      rater.rate_position(xy, rating, scratch);
      double best = 0.0;
      for (double t : rating.totals) best = std::max(best, t);
      INFO("position " << xy.transpose());
      const double coarse = rater.orientation_bound(xy, scratch);
      CHECK(best <= coarse);
      {  // From the groups near a disc around xy only (a cell of positions in the planner).
        const double radius = 0.05 + 0.5 * rng.uniform_real(), angle = 6.3 * rng.uniform_real();
        const Eigen::Vector2d centre =
            xy + radius * rng.uniform_real() * Eigen::Vector2d(std::cos(angle), std::sin(angle));
        std::vector<int> near;
        rater.utility_bound(centre, radius, &near);
        ViewRater::Scratch cell;
        const double from_near = rater.orientation_bound(xy, cell, &near);
        CHECK(best <= from_near);
        CHECK(from_near <= coarse * (1 + 1e-12));
        for (std::size_t k = 0; k < rating.size(); ++k)
          CHECK(rating.totals[k] <= cell.bound[static_cast<std::size_t>(rating.orientations[k])]);
      }
      for (std::size_t k = 0; k < rating.size(); ++k)
        CHECK(rating.totals[k] <= scratch.bound[static_cast<std::size_t>(rating.orientations[k])]);
      // Tightened for the orientations above a third of the best (the others keep the coarse
      // bound), and the rating of just the orientations still above it.
      const double need = best / 3;
      const double fine = rater.tighten_bound(xy, scratch, need);
      CHECK(best <= fine);
      CHECK(fine <= coarse);
      PositionRating live;
      ViewRater::Scratch other;
      rater.rate_position(xy, live, other, &scratch.live);
      std::size_t next = 0;
      for (std::size_t k = 0; k < rating.size(); ++k) {
        const auto o = static_cast<std::size_t>(rating.orientations[k]);
        CHECK(rating.totals[k] <= scratch.bound[o]);
        if (!scratch.live[o]) {
          CHECK(rating.totals[k] <= need);  // left out: it could not have mattered
          continue;
        }
        REQUIRE(next < live.size());
        CHECK(live.orientations[next] == rating.orientations[k]);
        CHECK(live.totals[next] == rating.totals[k]);  // the same sums, bit for bit
        ++next;
      }
      CHECK(next == live.size());
      ++positions;
      // Tighter than the bound that ignores the view's direction, where that one says anything.
      if (fine < rater.utility_bound(xy)) ++tight;
    }
  });
  CHECK(tight > positions / 2);
}
