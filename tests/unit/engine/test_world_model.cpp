#include <catch2/catch.hpp>

#include "engine/search/asr_session.hpp"
#include "engine/search/world_model.hpp"

using namespace asr;
using namespace asr::search;
using geometry::Pose;

namespace {
scene::ObjectObservation at(const std::string& type, double x, double y = 0.0) {
  scene::ObjectObservation o;
  o.type = type;
  o.instance_id = "1";
  o.pose = Pose(Eigen::Vector3d(x, y, 0.8), Eigen::Quaterniond::Identity());
  return o;
}
Pose view_at(double x, double yaw_deg) {
  return Pose(Eigen::Vector3d(x, 0, 1.41),
              Eigen::Quaterniond(
                  Eigen::AngleAxisd(geometry::deg_to_rad(yaw_deg), Eigen::Vector3d::UnitZ())));
}
// Two confirmations; a demonstration of one snapshot.
WorldModel confirming(std::vector<scene::ObjectObservation> snapshot) {
  WorldModelParameters p;
  p.confirmations = 2;
  WorldModel wm(p);
  scene::Demonstration demo;
  demo.snapshots.push_back(std::move(snapshot));
  wm.expect_from(demo);
  return wm;
}
// Two confirmations; a demonstration of a cup at x = 0 and a plate at x = 1.
WorldModel confirming_cup_and_plate() {
  return confirming({at("Cup", 0.0), at("Plate", 1.0)});
}
// One view that searches `types`, should see every place, and detects `found`.
void view_detecting(WorldModel& wm, const std::vector<scene::ObjectObservation>& found,
                    const std::vector<std::string>& types = {"Cup"}) {
  wm.begin_view();
  for (const auto& o : found) wm.add_detection(o);
  wm.end_view(types, [](const std::string&, const Pose&) { return true; });
}
}  // namespace

TEST_CASE("detections 5 cm apart merge, 15 cm apart stay two hypotheses", "[world_model]") {
  WorldModel wm;
  CHECK(wm.add_detection(at("Cup", 0.0)));
  CHECK_FALSE(wm.add_detection(at("Cup", 0.05)));  // merged: nothing new
  CHECK(wm.found_count({"Cup", "1"}) == 1);
  const auto found = wm.found_objects();
  REQUIRE(found.size() == 1);
  CHECK(found[0].pose.position.x() == Approx(0.025));  // running mean
  CHECK(wm.add_detection(at("Cup", 0.2)));             // 15 cm from the mean
  CHECK(wm.found_count({"Cup", "1"}) == 2);
  // Quaternions of either sign average correctly.
  WorldModel q;
  auto a = at("Plate", 0.0);
  auto b = at("Plate", 0.01);
  b.pose.orientation = Eigen::Quaterniond(-1, 0, 0, 0);
  q.add_detection(a);
  q.add_detection(b);
  CHECK(geometry::angular_distance(q.found_objects()[0].pose.orientation,
                                   Eigen::Quaterniond::Identity()) < 1e-9);
}

TEST_CASE("missing = expected − found, expected from the most crowded snapshot", "[world_model]") {
  scene::Demonstration d;
  d.category = "c";
  d.snapshots.push_back({at("Cup", 0), at("Plate", 1)});
  auto second = at("Cup", 2);
  second.instance_id = "2";
  d.snapshots.push_back({at("Cup", 0), second});
  WorldModel wm;
  wm.expect_from(d);
  CHECK(wm.expected().size() == 3);
  CHECK(wm.missing().size() == 3);
  wm.add_detection(at("Cup", 5));
  CHECK(wm.missing().size() == 2);
  CHECK(wm.missing().count({"Cup", "1"}) == 0);
  CHECK_FALSE(wm.all_found());
  wm.add_detection(second);
  wm.add_detection(at("Plate", 7));
  CHECK(wm.all_found());
}

TEST_CASE("viewport filter: 0.2 m / 10° away filters, 0.3 m does not", "[world_model]") {
  WorldModel wm;
  wm.record_viewport(Viewport{view_at(0, 0), {"Cup", "Plate"}, {}, 0.0, {}});
  CHECK(wm.not_yet_searched(view_at(0.2, 10), {"Cup", "Knife"}) ==
        std::vector<std::string>{"Knife"});
  CHECK(wm.not_yet_searched(view_at(0.3, 0), {"Cup", "Knife"}) ==
        std::vector<std::string>{"Cup", "Knife"});
  CHECK(wm.not_yet_searched(view_at(0.1, 20), {"Cup"}) == std::vector<std::string>{"Cup"});
}

TEST_CASE("a partial instance is contradicted by an object found elsewhere, not by one it matches",
          "[search]") {
  ism::SceneInstance inst;
  inst.missing = {{"Plate", "1"}, {"Cup", "1"}};
  ism::MatchedObject knife;
  knife.key = {"Knife", "1"};
  inst.objects = {knife};
  // Both missing objects still missing in the world: nothing contradicts the instance.
  std::map<ism::MemberKey, int> still = {{{"Plate", "1"}, 1}, {{"Cup", "1"}, 1}};
  CHECK_FALSE(search::contradicted_by_found(inst, still));
  // The cup was found, but this instance does not hold it: it expects it elsewhere.
  still.erase({"Cup", "1"});
  CHECK(search::contradicted_by_found(inst, still));
  // The cup also matched elsewhere in the instance's tree (a leaf occurring twice): no
  // contradiction, only a second occurrence left unmatched.
  ism::MatchedObject cup;
  cup.key = {"Cup", "1"};
  inst.objects.push_back(cup);
  CHECK_FALSE(search::contradicted_by_found(inst, still));
}

TEST_CASE("a detection tilted beyond the gate is a hypothesis of its own, any yaw merges",
          "[world_model]") {
  WorldModel wm;
  wm.add_detection(at("Plate", 0.0));
  auto yawed = at("Plate", 0.02);
  yawed.pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitZ()));
  CHECK_FALSE(wm.add_detection(yawed));  // symmetric about z: the same plate
  auto tilted = at("Plate", 0.02);
  tilted.pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX()));
  CHECK(wm.add_detection(tilted));  // 57° off: weighed on its own, not averaged in
  CHECK(wm.found_count({"Plate", "1"}) == 2);
  const auto found = wm.found_objects();
  CHECK(found[0].pose.position.x() == Approx(0.01));  // the mean of the two that agree
}

TEST_CASE(
    "with two confirmations, an object found once that a view should have seen again and did "
    "not is dropped, one seen again is confirmed",
    "[world_model]") {
  WorldModel wm = confirming_cup_and_plate();
  wm.begin_view();
  wm.add_detection(at("Cup", 0.0));
  wm.add_detection(at("Plate", 1.0));
  const auto everywhere = [](const std::string&, const Pose&) { return true; };
  CHECK(wm.end_view({"Cup", "Plate"}, everywhere) == false);  // found, not confirmed, not missed
  CHECK(wm.unconfirmed().size() == 2);
  CHECK(wm.missing().empty());
  // The next view sees both places: the cup is there again, the plate is not.
  wm.begin_view();
  wm.add_detection(at("Cup", 0.004));
  CHECK(wm.end_view({"Cup", "Plate"}, everywhere));
  CHECK(wm.unconfirmed().empty());
  CHECK(wm.found_count({"Cup", "1"}) == 1);
  CHECK(wm.missing() == std::map<ism::MemberKey, int>{{{"Plate", "1"}, 1}});
  // A view that does not search a type, or cannot see the place, counts no miss.
  wm.begin_view();
  wm.add_detection(at("Plate", 1.0));
  wm.end_view({"Plate"}, everywhere);
  wm.begin_view();
  CHECK_FALSE(wm.end_view({"Cup"}, everywhere));
  CHECK_FALSE(wm.end_view({"Plate"}, [](const std::string&, const Pose&) { return false; }));
  CHECK(wm.found_count({"Plate", "1"}) == 1);
  // A second cup far from the confirmed one fills no need: not to confirm, and dropped.
  wm.begin_view();
  wm.add_detection(at("Cup", 0.6));
  wm.end_view({"Cup"}, [](const std::string&, const Pose&) { return false; });
  CHECK(wm.found_count({"Cup", "1"}) == 2);
  CHECK(wm.unconfirmed().size() == 1);  // the plate only
  wm.drop_redundant();
  CHECK(wm.found_count({"Cup", "1"}) == 1);
  CHECK(wm.found_objects().front().pose.position.x() == Approx(0.002));
  // With one confirmation (the seed's) nothing is ever dropped.
  WorldModel seed;
  seed.begin_view();
  seed.add_detection(at("Cup", 0.0));
  seed.end_view({"Cup"}, everywhere);
  seed.begin_view();
  seed.end_view({"Cup"}, everywhere);
  CHECK(seed.found_count({"Cup", "1"}) == 1);
  CHECK(seed.unconfirmed().empty());
}

TEST_CASE(
    "with two confirmations, a detection where an unconfirmed object is but tilted beyond the "
    "gate is no miss of it: both stay until a detection that agrees with one confirms it",
    "[world_model]") {
  WorldModel wm = confirming_cup_and_plate();
  view_detecting(wm, {at("Cup", 0.0)});
  // A wrong pose of the cup where it stands: its own hypothesis, the first one seen, not missed.
  auto tilted = at("Cup", 0.01);
  tilted.pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitY()));
  view_detecting(wm, {tilted});
  CHECK(wm.found_count({"Cup", "1"}) == 2);
  CHECK(wm.unconfirmed().size() == 2);
  // The next view agrees with the first: it is confirmed, and the tilted one is missed there and
  // dropped (the confirmed one fills the need).
  view_detecting(wm, {at("Cup", 0.003)});
  REQUIRE(wm.found_count({"Cup", "1"}) == 1);
  CHECK(wm.unconfirmed().empty());
  const auto found = wm.found_objects();
  REQUIRE(found.size() == 1);
  CHECK(found[0].pose.position.x() == Approx(0.0015));
  CHECK(geometry::angle_between(found[0].pose.orientation * Eigen::Vector3d::UnitZ(),
                                Eigen::Vector3d::UnitZ()) < 1e-9);
}

TEST_CASE(
    "with two confirmations, a detection of an object expected once 0.2 m from where it was "
    "found is no miss of it (its hypotheses bounded in number), but of one expected twice it is "
    "another instance, and the first one is missed",
    "[world_model]") {
  WorldModel once = confirming_cup_and_plate();
  view_detecting(once, {at("Cup", 0.0)});
  view_detecting(once, {at("Cup", 0.2)});  // a wrong pose, or the first one was
  CHECK(once.found_count({"Cup", "1"}) == 2);
  view_detecting(once, {at("Cup", 0.201)});  // agrees with the second: the first is missed
  REQUIRE(once.found_count({"Cup", "1"}) == 1);
  CHECK(once.found_objects().front().pose.position.x() == Approx(0.2005));
  CHECK(once.unconfirmed().empty());
  // A detector that reports it somewhere else in every view leaves a bounded number of
  // hypotheses, and the confirmed one stays.
  for (int i = 1; i <= 500; ++i) view_detecting(once, {at("Cup", 0.3 * i, 0.5)});
  CHECK(once.found_count({"Cup", "1"}) == static_cast<int>(kMaxHypothesesPerKey));
  once.drop_redundant();
  REQUIRE(once.found_count({"Cup", "1"}) == 1);
  CHECK(once.found_objects().front().pose.position.x() == Approx(0.2005));

  WorldModel twice = confirming({at("Cup", 0.0), at("Cup", 0.5)});
  view_detecting(twice, {at("Cup", 0.0)});
  view_detecting(twice, {at("Cup", 0.2)});
  REQUIRE(twice.found_count({"Cup", "1"}) == 1);
  CHECK(twice.found_objects().front().pose.position.x() == Approx(0.2));
}

TEST_CASE(
    "unconfirmed objects remember where the robot stood when they were seen, and set aside they "
    "are "
    "missing until one more detection there confirms them",
    "[world_model]") {
  WorldModel wm = confirming_cup_and_plate();
  const robot::RobotConfiguration there{1.0, 2.0, 0.5, 0.1, -0.3};
  const auto nowhere = [](const std::string&, const Pose&) { return false; };
  wm.begin_view(there);
  wm.add_detection(at("Cup", 0.0));
  wm.add_detection(at("Plate", 1.0));
  wm.end_view({"Cup", "Plate"}, nowhere);
  wm.begin_view({});
  wm.add_detection(at("Cup", 0.004));  // the cup is confirmed
  wm.end_view({"Cup"}, nowhere);
  auto open = wm.unconfirmed();
  REQUIRE(open.size() == 1);
  CHECK(open[0].key.type == "Plate");
  CHECK(open[0].seen_from.x == 1.0);
  CHECK(open[0].seen_from.tilt == -0.3);
  CHECK_FALSE(open[0].looked_again);
  wm.mark_looked_again(open[0]);
  CHECK(wm.unconfirmed().at(0).looked_again);
  CHECK(wm.suspend_unconfirmed() == 1);
  CHECK(wm.found_count({"Cup", "1"}) == 1);
  CHECK(wm.missing() == std::map<ism::MemberKey, int>{{{"Plate", "1"}, 1}});
  CHECK(wm.unconfirmed().empty());
  CHECK(wm.found_objects().size() == 1);
  CHECK(wm.suspend_unconfirmed() == 0);
  // Seen there once more, much later: the two detections confirm it.
  wm.begin_view({});
  CHECK(wm.add_detection(at("Plate", 1.003)));
  wm.end_view({"Plate"}, nowhere);
  CHECK(wm.missing().empty());
  CHECK(wm.unconfirmed().empty());
  CHECK(wm.found_objects().size() == 2);
}

TEST_CASE(
    "confirmations left to the robot: one for an exact detector, two for one that errs, and a "
    "number chosen stays",
    "[world_model]") {
  RobotCapabilities exact, erring;
  exact.exact_detector = true;
  WorldModelParameters p;
  REQUIRE(p.confirmations == 0);
  choose_confirmations(p, exact);
  CHECK(p.confirmations == 1);
  WorldModelParameters q;
  choose_confirmations(q, erring);
  CHECK(q.confirmations == 2);
  WorldModelParameters chosen;
  chosen.confirmations = 3;
  choose_confirmations(chosen, exact);
  CHECK(chosen.confirmations == 3);
}

TEST_CASE(
    "the places of objects given up are released for the search, after the view that gave "
    "them up",
    "[world_model]") {
  WorldModel wm = confirming_cup_and_plate();
  const auto everywhere = [](const std::string&, const Pose&) { return true; };
  const auto nowhere = [](const std::string&, const Pose&) { return false; };
  wm.begin_view();
  wm.add_detection(at("Cup", 0.0));
  wm.add_detection(at("Plate", 1.0));
  wm.end_view({"Cup", "Plate"}, nowhere);
  wm.record_viewport({view_at(0, 0), {"Cup", "Plate"}, {}, 0.0, {"Cup", "Plate"}});
  CHECK(wm.released().empty());  // found, not given up
  // A view that should have seen the plate again and did not drops it: its place is released
  // once that view's viewport is recorded, not before.
  wm.begin_view();
  wm.add_detection(at("Cup", 0.003));
  wm.end_view({"Cup", "Plate"}, everywhere);
  CHECK(wm.released().empty());
  wm.record_viewport({view_at(0.5, 0), {"Cup", "Plate"}, {}, 1.0, {"Cup"}});
  REQUIRE(wm.released().size() == 1);
  CHECK(wm.released()[0].type == "Plate");
  CHECK(wm.released()[0].position.isApprox(Eigen::Vector3d(1.0, 0, 0.8)));
  CHECK(wm.released()[0].after_viewports == 2);
  // One set aside is released at once, after the viewports so far.
  wm.begin_view();
  wm.add_detection(at("Plate", 2.0));
  wm.end_view({"Plate"}, nowhere);
  wm.record_viewport({view_at(1.0, 0), {"Plate"}, {}, 2.0, {"Plate"}});
  CHECK(wm.suspend_unconfirmed() == 1);
  REQUIRE(wm.released().size() == 2);
  CHECK(wm.released()[1].position.x() == Approx(2.0));
  CHECK(wm.released()[1].after_viewports == 3);
}
