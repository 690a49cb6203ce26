// The session matrix with the default rater: every bundled world × seeds 1…5 × two start poses.
// Goal (issue "Search quality"): every run succeeds. Until it does, this guards the rate reached
// (docs/PERFORMANCE.md, bench_session_matrix) and that every run ends cleanly.
#include <catch2/catch.hpp>
#include <map>

#include "tests/support/session_matrix.hpp"

using namespace asr;

TEST_CASE("session matrix, default rater: success rate per world and clean endings",
          "[real][session][matrix]") {
  const test::BundledWorlds bundled(ASR_DATA_DIR);
  std::vector<test::MatrixCell> cells;
  for (const auto& c : test::full_matrix(bundled)) {
    if (c.rater == search::SessionConfig{}.recognition.rater) cells.push_back(c);
  }
  REQUIRE(cells.size() == 40);
  std::map<std::string, int> successes;
  for (const auto& r : test::run_cells(bundled, cells)) {
    INFO(r.describe());
    successes[r.cell.world] += r.success();
    // A run that does not succeed ends on a limit or by exhaustion, never aborted.
    CHECK(r.outcome != search::Outcome::Aborted);
    CHECK(r.outcome != search::Outcome::None);
    // Whatever it reports, it found where the world placed it (checked within 5 cm).
    CHECK(r.found == r.new_object_views.size());
  }
  // The rates of docs/PERFORMANCE.md ("Session matrix"); raise them as the search improves.
  CHECK(successes["scene_a"] == 10);
  CHECK(successes["scene_b"] == 10);
  CHECK(successes["story_1_all_in_schrank"] >= 8);
  CHECK(successes["story_1"] == 10);
}
