// The session matrix with the default rater: every bundled world × seeds 1…5 × two start poses
// (bench_session_matrix prints it with both raters and our departures switched one at a time).
#include <catch2/catch.hpp>

#include "tests/support/session_matrix.hpp"

using namespace asr;

TEST_CASE("session matrix, default rater: every run succeeds", "[real][session][matrix]") {
  const test::BundledWorlds bundled(ASR_DATA_DIR);
  std::vector<test::MatrixCell> cells;
  for (const auto& c : test::full_matrix(bundled)) {
    if (c.rater == search::SessionConfig{}.recognition.rater) cells.push_back(c);
  }
  REQUIRE(cells.size() == 40);
  for (const auto& r : test::run_cells(bundled, cells)) {
    INFO(r.describe());
    CHECK(r.success());
    CHECK(r.views <= 200);
    // Whatever it reports, it found where the world placed it (checked within 5 cm).
    CHECK(r.found == r.new_object_views.size());
  }
}
