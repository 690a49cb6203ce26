// The robot protocol's JSON and the recording of a robot's answers: what is written reads back
// exactly (which makes a session rebuilt from recorded answers the same session), and bad
// fields are named.
#include <catch2/catch.hpp>
#include <random>

#include "engine/common/error.hpp"
#include "robot_adapters/protocol/robot_protocol.hpp"
#include "robot_adapters/recording_port.hpp"
#include "robot_adapters/sim/sim_robot.hpp"

using namespace asr;
using namespace asr::robot_adapters;
namespace rp = asr::robot_protocol;
using json = nlohmann::json;

namespace {

geometry::Pose random_pose(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return geometry::Pose(Eigen::Vector3d(n(rng), n(rng), n(rng)),
                        Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)));
}

std::string pointer_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.pointer();
  }
  return "(accepted)";
}

// A robot that must not be called (the answers come from the record).
class DeadRobot final : public search::RobotPort {
 public:
  search::RobotCapabilities capabilities() override { throw std::logic_error("called"); }
  search::RobotState state() override { throw std::logic_error("called"); }
  search::MoveResult move_to(const robot::RobotConfiguration&) override {
    throw std::logic_error("called");
  }
  search::DetectionResult detect(const std::vector<std::string>&) override {
    throw std::logic_error("called");
  }
};

// A robot whose detector fails.
class FailingRobot final : public search::RobotPort {
 public:
  search::RobotCapabilities capabilities() override { return {}; }
  search::RobotState state() override { return {}; }
  search::MoveResult move_to(const robot::RobotConfiguration&) override { return {}; }
  search::DetectionResult detect(const std::vector<std::string>&) override {
    throw search::RobotError(search::RobotFailure::Error, "POST /detect", "HTTP 503: lens cap on");
  }
};

}  // namespace

TEST_CASE("poses and detections read back bit for bit (up to the quaternion's sign)",
          "[protocol]") {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 2000; ++i) {
    search::DetectionResult d;
    d.seconds = 2.5;
    d.objects.push_back({"Cup", "c-1", random_pose(rng), 0.75});
    const auto back = rp::read_detection_result(json::parse(rp::write_detection_result(d).dump()));
    REQUIRE(back.objects.size() == 1);
    const auto& a = d.objects[0].pose;
    const auto& b = back.objects[0].pose;
    CHECK(a.position == b.position);
    const double sign = a.orientation.w() * b.orientation.w() < 0 ? -1.0 : 1.0;
    CHECK(a.orientation.coeffs() == sign * b.orientation.coeffs());
    // Written again, it is the same text: reading is idempotent.
    CHECK(rp::write_detection_result(back).dump() == rp::write_detection_result(d).dump());
  }
}

TEST_CASE("normalizing a quaternion twice changes nothing", "[protocol][geometry]") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 10000; ++i) {
    const Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
    const auto once = geometry::unit(q);
    CHECK(std::abs(once.norm() - 1.0) < 1e-15);
    CHECK(geometry::unit(once).coeffs() == once.coeffs());
  }
}

TEST_CASE("capabilities and move results round-trip, bad fields are named", "[protocol]") {
  search::RobotCapabilities c;
  c.name = "test";
  c.robot.tilt_min_rad = -0.5;
  c.robot.pan_axis_offset_m = {0.01, -0.02};
  c.frustum.fcp_m = 2.0;
  c.base_speed_m_s = 0.5;
  c.detectable_types = {"Cup", "Plate"};
  const auto back = rp::read_capabilities(rp::write_capabilities(c));
  CHECK(back.name == "test");
  CHECK(back.robot.tilt_min_rad == -0.5);
  CHECK(back.robot.pan_axis_offset_m == c.robot.pan_axis_offset_m);
  CHECK(back.frustum.fcp_m == 2.0);
  CHECK(back.base_speed_m_s == 0.5);
  CHECK(back.detectable_types == c.detectable_types);
  CHECK_FALSE(back.deterministic);  // a robot elsewhere is never replayed by repetition
  CHECK_FALSE(back.exact_detector);
  c.exact_detector = true;
  CHECK(rp::read_capabilities(rp::write_capabilities(c)).exact_detector);
  c.exact_detector = false;

  json j = rp::write_capabilities(c);
  j["protocol_version"] = 2;
  CHECK(pointer_of([&] { rp::read_capabilities(j); }) == "/protocol_version");
  j = rp::write_capabilities(c);
  j["frustum"]["fcp_m"] = 0.1;
  CHECK(pointer_of([&] { rp::read_capabilities(j); }) == "/frustum/fcp_m");
  j = rp::write_capabilities(c);
  j["speeds"]["warp"] = 9;
  CHECK(pointer_of([&] { rp::read_capabilities(j); }) == "/speeds/warp");
  j = rp::write_capabilities(c);
  j["exact_detector"] = "yes";
  CHECK(pointer_of([&] { rp::read_capabilities(j); }) == "/exact_detector");
  j.erase("exact_detector");  // optional: a robot that does not say is not exact
  CHECK_FALSE(rp::read_capabilities(j).exact_detector);

  search::MoveResult m{false, {1, 2, 0.5, 0.1, -0.2}, 3.5, "blocked"};
  const auto mb = rp::read_move_result(rp::write_move_result(m));
  CHECK_FALSE(mb.reached);
  CHECK(mb.configuration.tilt == -0.2);
  CHECK(mb.error == "blocked");
  // A 422 problem carries the result's fields and says why in `detail`.
  json problem = rp::write_move_result({false, {1, 2, 0, 0, 0}, 0.0, ""});
  problem["detail"] = "occupied";
  CHECK(rp::read_move_result(problem).error == "occupied");
  CHECK(pointer_of([] {
          rp::read_move_request({{"goal", {{"x", 1}, {"y", "2"}, {"theta", 0}}}});
        }) == "/goal/y");
  CHECK(pointer_of([] {
          rp::read_detection_result(
              {{"seconds", 1},
               {"objects",
                {{{"type", "Cup"},
                  {"pose", {{"position", {0, 0, 0}}, {"orientation", {1, 0, 0, 0}}}},
                  {"confidence", 2}}}}});
        }) == "/objects/0/confidence");
}

TEST_CASE("recorded answers replay without the robot, failures included", "[protocol][recording]") {
  scene::ObjectPlacement cup;
  cup.type = "Cup";
  cup.instance_id = "1";
  cup.pose = geometry::Pose(
      Eigen::Vector3d(0.95, 0.0, 1.41),
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(-1, 0, 0)));
  SimRobot sim({cup}, {}, {}, {0, 0, 0, 0, 0});
  RecordingPort live(sim, {});
  const auto caps = live.capabilities();
  const auto d1 = live.detect({"Cup"});
  const auto m = live.move_to({0.3, 0.1, 0.2, 0.0, 0.0});
  const auto s = live.state();
  const auto calls = live.take_new_calls();
  REQUIRE(calls.size() == 4);
  CHECK(live.take_new_calls().empty());

  DeadRobot dead;
  RecordingPort replay(dead, calls);
  CHECK(replay.replaying());
  CHECK(replay.capabilities().name == caps.name);
  const auto d2 = replay.detect({"Cup"});
  REQUIRE(d2.objects.size() == d1.objects.size());
  CHECK(d2.objects[0].pose.position == d1.objects[0].pose.position);
  CHECK(replay.move_to({0.3, 0.1, 0.2, 0.0, 0.0}).configuration.x == m.configuration.x);
  CHECK(replay.state().view.position == s.view.position);
  CHECK_FALSE(replay.replaying());
  CHECK_THROWS_AS(replay.state(), std::logic_error);  // now live: the dead robot is called
  CHECK(replay.take_new_calls().empty());

  RecordingPort out_of_order(dead, calls);
  CHECK_THROWS_AS(out_of_order.state(), std::logic_error);  // capabilities were asked first

  FailingRobot failing;
  RecordingPort rec(failing, {});
  CHECK_THROWS_AS(rec.detect({"Cup"}), search::RobotError);
  const auto failure = rec.take_new_calls();
  REQUIRE(failure.size() == 1);
  CHECK(failure[0].kind == RobotCallKind::Failure);
  RecordingPort again(dead, failure);
  try {
    again.detect({"Cup"});
    FAIL("no error");
  } catch (const search::RobotError& e) {
    CHECK(e.failure() == search::RobotFailure::Error);
    CHECK(e.call() == "POST /detect");
    CHECK(e.message() == "HTTP 503: lens cap on");
  }
}
