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

}  // namespace

TEST_CASE("coverage search: views are taken until every place is searched, then none",
          "[coverage]") {
  const nbv::NbvParameters nbv;
  const scene::CostGrid grid(room(), nbv.occupancy_threshold, nbv.robot_radius_m, nbv.inflation_m);
  const robot::RobotConfiguration start{0, 0, 0, 0, 0};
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
  const nbv::NbvParameters nbv;
  const scene::CostGrid grid(room(), nbv.occupancy_threshold, nbv.robot_radius_m, nbv.inflation_m);
  const robot::RobotConfiguration start{0, 0, 0, 0, 0};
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
