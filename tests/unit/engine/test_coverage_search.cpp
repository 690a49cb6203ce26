// Uninformed search by coverage (engine/search/coverage_search).
#include <catch2/catch.hpp>

#include "engine/search/coverage_search.hpp"

using namespace asr;
using search::CoverageParameters;
using search::CoverageSearch;

namespace {

// A 6 m square room: free inside, a 0.6 m band of unknown "furniture" along one wall (x > 2.4),
// walls (occupied) around.
scene::OccupancyGrid room() {
  scene::OccupancyGrid g;
  g.resolution_m = 0.05;
  g.origin_x_m = -3;
  g.origin_y_m = -3;
  g.width = g.height = 120;
  g.cells.assign(static_cast<std::size_t>(g.width) * g.height, 0);
  for (int r = 0; r < g.height; ++r) {
    for (int c = 0; c < g.width; ++c) {
      auto& v = g.cells[static_cast<std::size_t>(r) * g.width + c];
      const double x = g.origin_x_m + (c + 0.5) * g.resolution_m;
      if (r < 2 || c < 2 || r >= g.height - 2 || c >= g.width - 2) {
        v = 100;
      } else if (x > 2.4) {
        v = -1;
      }
    }
  }
  return g;
}

// The room's cost grid with the default planner parameters, and a start in its middle.
struct Room {
  nbv::NbvParameters nbv;
  scene::CostGrid grid{room(), nbv.occupancy_threshold, nbv.robot_radius_m, nbv.inflation_m};
  robot::RobotConfiguration start{0, 0, 0, 0, 0};
};

}  // namespace

TEST_CASE("coverage search: views are taken until every place is searched, then none",
          "[coverage]") {
  const Room r;
  const auto& [nbv, grid, start] = r;
  CoverageSearch search({}, nbv, &grid, start, {"A", "B"}, 0.8, 0.8);
  REQUIRE(search.target_count() > 0);
  REQUIRE(search.view_count() > 0);
  int taken = 0;
  std::vector<geometry::Pose> views;
  robot::RobotConfiguration at = start;
  while (auto v = search.next({"A"}, at)) {
    CHECK(v->gain > 0);
    CHECK(v->types == std::vector<std::string>{"A"});  // only missing types
    search.record(v->view, v->types);
    views.push_back(v->view);
    ++taken;
    REQUIRE(taken <= static_cast<int>(search.view_count()));
  }
  CHECK(taken > 0);
  CHECK_FALSE(search.next({"A"}, at));
  // Searching for A did not search for B: B still has places to look at.
  CHECK(search.next({"B"}, at));

  // Same input, same order.
  CoverageSearch again({}, nbv, &grid, start, {"A", "B"}, 0.8, 0.8);
  for (const auto& v : views) {
    const auto w = again.next({"A"}, at);
    REQUIRE(w);
    CHECK(w->view.position.isApprox(v.position));
    CHECK(w->view.orientation.isApprox(v.orientation));
    again.record(w->view, w->types);
  }
}

TEST_CASE("coverage search: recorded viewports count as searched", "[coverage]") {
  const Room r;
  const auto& [nbv, grid, start] = r;
  CoverageSearch a({}, nbv, &grid, start, {"A"}, 0.8, 0.8);
  CoverageSearch b({}, nbv, &grid, start, {"A"}, 0.8, 0.8);
  const auto first = a.next({"A"}, start);
  REQUIRE(first);
  // b learns that the first view's places were searched (as if informed search had been there):
  // it does not propose that view first.
  b.record(first->view, {"A"});
  b.record(first->view, {"unknown type"});  // ignored
  const auto second = b.next({"A"}, start);
  REQUIRE(second);
  const bool same = second->view.position.isApprox(first->view.position) &&
                    second->view.orientation.isApprox(first->view.orientation);
  CHECK_FALSE(same);
  CHECK_FALSE(a.next({}, start));  // nothing missing: nothing to search
}

namespace {

// Views taken until `type` is searched everywhere a view can search it.
int views_until_searched(CoverageSearch& search, const std::string& type) {
  int taken = 0;
  const robot::RobotConfiguration at{0, 0, 0, 0, 0};
  while (auto v = search.next({type}, at)) {
    search.record(v->view, v->types);
    ++taken;
  }
  return taken;
}

}  // namespace

TEST_CASE("coverage search: how a type was demonstrated to lie decides which looks search it",
          "[coverage]") {
  const Room r;
  const auto& [nbv, grid, start] = r;
  CoverageParameters p;
  // Seen from above (a plate lying flat), from below only (under a shelf), and the planar rule.
  p.facing_lines_by_type["Flat"] = {{Eigen::Vector3d(0, 0, 1)}};
  p.facing_lines_by_type["Underside"] = {{Eigen::Vector3d(0, 0, -1)}};
  // Targets below the head: every look at them is from above.
  const double z = nbv.robot.head_height_m - 0.6;
  CoverageSearch search(p, nbv, &grid, start, {"Flat", "Planar", "Underside"}, z, z);

  // A look from above searches every facing of the flat type at once: a first look gains all
  // sectors, and fewer views search everything than for a type that faces one way.
  const auto first = search.next({"Flat"}, start);
  REQUIRE(first);
  CHECK(first->gain % (2 * p.facing_sectors) == 0);  // sectors + the first-look weight, per target
  CoverageSearch flat(p, nbv, &grid, start, {"Flat", "Planar"}, z, z);
  CoverageSearch planar(p, nbv, &grid, start, {"Flat", "Planar"}, z, z);
  const int flat_views = views_until_searched(flat, "Flat");
  const int planar_views = views_until_searched(planar, "Planar");
  CHECK(flat_views > 0);
  CHECK(flat_views < planar_views);
  // A type seen only from below is searched by no look from a head above it.
  CHECK_FALSE(search.next({"Underside"}, start));
  // Several demonstrated orientations: a look searches what one of them shows.
  CoverageParameters both = p;
  both.facing_lines_by_type["Either"] = {{Eigen::Vector3d(0, 0, -1)}, {Eigen::Vector3d(0, 0, 1)}};
  CoverageSearch either(both, nbv, &grid, start, {"Either", "Flat"}, z, z);
  CoverageSearch flat_again(both, nbv, &grid, start, {"Either", "Flat"}, z, z);
  CHECK(views_until_searched(either, "Either") == views_until_searched(flat_again, "Flat"));
}

TEST_CASE(
    "coverage search: a near look searches a type with lines of sight only when a second one "
    "comes",
    "[coverage]") {
  const Room r;
  const auto& [nbv, grid, start] = r;
  const double z = nbv.robot.head_height_m - 0.6;
  auto views = [&](double slack, const std::string& type) {
    CoverageParameters p;
    p.facing_lines_by_type["Flat"] = {{Eigen::Vector3d(0, 0, 1)}};
    p.line_look_slack_m = slack;
    CoverageSearch search(p, nbv, &grid, start, {"Flat", "Planar"}, z, z);
    return views_until_searched(search, type);
  };
  // With no slack every covering look is sure; with a slack wider than any frustum every look is
  // near, and each place needs two of them.
  const int sure = views(0.0, "Flat"), near = views(10.0, "Flat");
  CHECK(sure > 0);
  CHECK(near > sure);
  CHECK(views(-1.0, "Flat") >= sure);  // the default: half a lattice cell
  CHECK(views(-1.0, "Flat") <= near);
  // A type without lines keeps the planar rule, whatever the slack.
  CHECK(views(0.0, "Planar") == views(10.0, "Planar"));
}

TEST_CASE("coverage search: a reopened place is searched again, by a view taken before if need be",
          "[coverage]") {
  const Room r;
  const auto& [nbv, grid, start] = r;
  CoverageSearch search({}, nbv, &grid, start, {"A", "B"}, 0.8, 0.8);
  std::vector<geometry::Pose> taken;
  while (auto v = search.next({"A"}, start)) {
    search.record(v->view, v->types);
    taken.push_back(v->view);
  }
  REQUIRE_FALSE(taken.empty());
  // Reopening for another type, or where no target lies, changes nothing for A.
  search.reopen("B", Eigen::Vector3d(2.7, 0, 0.8), 0.2);
  search.reopen("A", Eigen::Vector3d(0, 0, 0.8), 0.2);  // the free middle of the room
  CHECK_FALSE(search.next({"A"}, start));
  // Reopened at the furniture: one view searches it again, one that was taken before.
  search.reopen("A", Eigen::Vector3d(2.7, 0, 0.8), 0.2);
  const auto again = search.next({"A"}, start);
  REQUIRE(again);
  CHECK(again->gain > 0);
  CHECK(std::any_of(taken.begin(), taken.end(), [&](const geometry::Pose& t) {
    return t.position.isApprox(again->view.position) &&
           t.orientation.isApprox(again->view.orientation);
  }));
  search.record(again->view, again->types);
  int more = 0;
  while (auto v = search.next({"A"}, start)) {
    search.record(v->view, v->types);
    REQUIRE(++more < 50);
  }
}

namespace {
// How many views the search takes, from the start, before one looks at `place` (its axis passes
// within 0.3 m of it, 0.4–3 m ahead).
int views_before_looking_at(CoverageSearch& search, const Eigen::Vector3d& place,
                            const robot::RobotConfiguration& start) {
  int n = 0;
  while (auto v = search.next({"A"}, start)) {
    const Eigen::Vector3d axis = v->view.orientation * Eigen::Vector3d::UnitX();
    const Eigen::Vector3d to = place - v->view.position;
    const double ahead = to.dot(axis);
    if (ahead > 0.4 && ahead < 3.0 && (to - ahead * axis).norm() < 0.3) return n;
    search.record(v->view, v->types);
    ++n;
  }
  return n;
}
}  // namespace

TEST_CASE("coverage search: places near where a type was demonstrated are searched first",
          "[coverage]") {
  const Room r;
  const auto& [nbv, grid, start] = r;
  // A was demonstrated at the far end of the furniture band; the robot starts in the middle.
  const Eigen::Vector3d demonstrated(2.6, 2.2, 0.8);
  const Eigen::Vector3d nearby(2.6, 1.6, 0.8);  // 0.6 m away, within the default 1 m
  CoverageParameters plain;
  plain.demonstrated_weight = 1.0;
  plain.demonstrated_by_type["A"] = {demonstrated};
  CoverageParameters weighed = plain;
  weighed.demonstrated_weight = 3.0;
  CoverageSearch a(plain, nbv, &grid, start, {"A"}, 0.8, 0.8);
  CoverageSearch b(weighed, nbv, &grid, start, {"A"}, 0.8, 0.8);
  const int before = views_before_looking_at(a, nearby, start);
  const int now = views_before_looking_at(b, nearby, start);
  INFO("views before one looks near the demonstrated place: " << before << " plain, " << now
                                                              << " weighed");
  CHECK(now < before);
  CHECK(now <= 2);
  // Another type's demonstrations change nothing for A.
  CoverageParameters other = weighed;
  other.demonstrated_by_type = {{"B", {demonstrated}}};
  CoverageSearch c(other, nbv, &grid, start, {"A", "B"}, 0.8, 0.8);
  CHECK(views_before_looking_at(c, nearby, start) == before);
}
