// The simulated MILD in the story_1 world with the real object metadata.
#include <catch2/catch.hpp>

#include "robot_adapters/sim/sim_robot.hpp"
#include "storage/database.hpp"
#include "storage/environment_store.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/text_numbers.hpp"
#include "storage/object_type_store.hpp"
#include "tests/support/temp_dir.hpp"

using namespace asr;
using asr::test::asr_ros_data;
using asr::test::asr_ros_objects;

TEST_CASE("story_1 world: looking at the Cup from around it detects it where it is",
          "[real][sim]") {
  test::TempDir dir;
  storage::Database db(dir.file("asr.sqlite"));
  auto c = db.acquire();
  storage::import_world_xml(*c, storage::read_file(asr_ros_data("worlds/story_1.xml"), 1 << 20),
                            "story_1");
  storage::import_bounding_boxes_xml(
      *c, storage::read_file(asr_ros_data("worlds/bounding_box_corners.xml"), 1 << 20));
  storage::import_objects_folder(*c, asr_ros_objects());
  const auto env = storage::get_environment(*c, "story_1");
  REQUIRE(env);
  std::map<std::string, scene::ObjectTypeInfo> types;
  for (const auto& t : storage::list_object_types(*c)) types[t.type] = t;
  const auto cup = std::find_if(env->objects.begin(), env->objects.end(),
                                [](const auto& o) { return o.type == "Cup"; });
  REQUIRE(cup != env->objects.end());
  const auto robot = robot::RobotDescription::mild();
  const double drop = robot.head_height_m - cup->pose.position.z();
  const double horizontal = std::sqrt(0.95 * 0.95 - drop * drop);
  int detected = 0;
  for (int k = 0; k < 12; ++k) {
    const double az = geometry::deg_to_rad(30.0 * k);
    const Eigen::Vector3d camera(cup->pose.position.x() - horizontal * std::cos(az),
                                 cup->pose.position.y() - horizontal * std::sin(az),
                                 robot.head_height_m);
    const Eigen::Vector3d dir = (cup->pose.position - camera).normalized();
    const geometry::Pose view(
        camera,
        Eigen::Quaterniond(Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(-std::asin(dir.z()), Eigen::Vector3d::UnitY())));
    const auto config = robot::inverse_kinematics(robot, view, {});
    REQUIRE(config);
    robot_adapters::SimRobot sim(env->objects, types, {}, *config);
    const auto d = sim.detect({"Cup"});
    CHECK(d.seconds == Approx(2.0 + types["Cup"].detection_seconds));
    for (const auto& o : d.objects) {
      CHECK(o.type == "Cup");
      CHECK(o.pose.is_approx(cup->pose, 1e-9, 1e-9));
      ++detected;
    }
  }
  CHECK(detected >= 1);
  // Looking 60° past it: outside the 30° field of view, not detected.
  const Eigen::Vector3d camera(cup->pose.position.x() - horizontal, cup->pose.position.y(),
                               robot.head_height_m);
  const geometry::Pose away(camera, Eigen::Quaterniond(Eigen::AngleAxisd(
                                        geometry::deg_to_rad(60), Eigen::Vector3d::UnitZ())));
  const auto config = robot::inverse_kinematics(robot, away, {});
  REQUIRE(config);
  robot_adapters::SimRobot sim(env->objects, types, {}, *config);
  CHECK(sim.detect({"Cup"}).objects.empty());
}
