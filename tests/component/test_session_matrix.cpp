// The session matrix with the default rater: every bundled world × seeds 1…5 × two start poses
// (bench_session_matrix prints it with both raters and our departures switched one at a time),
// and the same under the original's detector noise with found objects confirmed.
#include <algorithm>
#include <catch2/catch.hpp>

#include "tests/support/session_matrix.hpp"

using namespace asr;

namespace {
// The default rater's cells of the worlds `keep` accepts, under the original's detector noise.
std::vector<test::MatrixCell> original_noise_cells(const test::BundledWorlds& bundled,
                                                   bool (*keep)(const std::string& world)) {
  test::Sensing original;
  original.name = "original";
  original.detector = robot_adapters::detector_preset(robot_adapters::DetectorPreset::Original);
  std::vector<test::MatrixCell> cells;
  for (auto c : test::full_matrix(bundled)) {
    if (c.rater != search::SessionConfig{}.recognition.rater || !keep(c.world)) continue;
    c.sensing = original;
    cells.push_back(c);
  }
  return cells;
}
}  // namespace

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

TEST_CASE(
    "session matrix under the original's detector noise, with the defaults (found objects "
    "confirmed): every run succeeds, truly, with found objects within 3 cm",
    "[real][session][matrix][sensing]") {
  const test::BundledWorlds bundled(ASR_DATA_DIR);
  const auto cells = original_noise_cells(bundled, [](const std::string&) { return true; });
  REQUIRE(cells.size() == 40);
  double worst = 0;
  for (const auto& r : test::run_cells(bundled, cells)) {
    INFO(r.describe());
    CHECK(r.success());
    CHECK_FALSE(r.false_success());
    CHECK(r.wrong_found == 0);
    for (double e : r.found_error_m) worst = std::max(worst, e);
    // The noise is there: found objects are near, not at, their placements.
    CHECK(std::any_of(r.found_error_m.begin(), r.found_error_m.end(),
                      [](double e) { return e > 0.0; }));
  }
  CHECK(worst < 0.03);
}

TEST_CASE(
    "session matrix with false positives at 1 % per detection, with the defaults: no success "
    "rests on an object the world does not hold there",
    "[real][session][matrix][sensing]") {
  const test::BundledWorlds bundled(ASR_DATA_DIR);
  const auto variants = test::sensing_variants();
  const auto fp = std::find_if(variants.begin(), variants.end(), [](const test::Sensing& s) {
    return s.detector.false_positive_rate > 0;
  });
  REQUIRE(fp != variants.end());
  std::vector<test::MatrixCell> cells;
  for (auto c : test::full_matrix(bundled)) {
    if (c.rater != search::SessionConfig{}.recognition.rater) continue;
    c.sensing = *fp;
    cells.push_back(c);
  }
  REQUIRE(cells.size() == 40);
  for (const auto& r : test::run_cells(bundled, cells)) {
    INFO(r.describe());
    CHECK_FALSE(r.false_success());
  }
  // The false positives are there to be taken: the seed's world model (one detection is enough)
  // ends some of the same runs in a false success, or this test says nothing.
  const auto seed = [](search::SessionConfig& c) { c.world_model.confirmations = 1; };
  int fooled = 0;
  for (const auto& r : test::run_cells(bundled, cells, seed)) fooled += r.false_success();
  CHECK(fooled > 0);
}

TEST_CASE(
    "session matrix with a base that stops off its goal: the cupboard world's runs all succeed, "
    "the robot looking back at unconfirmed objects from where it was sent, not where it stopped",
    "[real][session][matrix][sensing]") {
  const test::BundledWorlds bundled(ASR_DATA_DIR);
  const auto variants = test::sensing_variants();
  const auto noisy = std::find_if(variants.begin(), variants.end(), [](const test::Sensing& s) {
    return s.motion.base_position_noise_m > 0;
  });
  REQUIRE(noisy != variants.end());
  std::vector<test::MatrixCell> cells;
  for (auto c : test::full_matrix(bundled)) {
    if (c.rater != search::SessionConfig{}.recognition.rater) continue;
    if (c.world != "story_1_all_in_schrank") continue;  // its plate is seen from a corridor
    c.sensing = *noisy;
    cells.push_back(c);
  }
  REQUIRE(cells.size() == 10);
  for (const auto& r : test::run_cells(bundled, cells)) {
    INFO(r.describe());
    CHECK(r.success());
    CHECK_FALSE(r.false_success());
  }
}

TEST_CASE(
    "session matrix under the original's noise, the breakfast worlds: confirmations that aim the "
    "head at groups of unconfirmed objects take fewer views in all than those without",
    "[real][session][matrix][sensing]") {
  const test::BundledWorlds bundled(ASR_DATA_DIR);
  const auto cells = original_noise_cells(
      bundled, [](const std::string& w) { return w == "scene_a" || w == "scene_b"; });
  REQUIRE(cells.size() == 20);
  const auto without = [](search::SessionConfig& c) { c.confirm_groups = false; };
  int views = 0, views_without = 0;
  for (const auto& r : test::run_cells(bundled, cells)) {
    INFO(r.describe());
    CHECK(r.success());
    CHECK_FALSE(r.false_success());
    views += r.views;
  }
  for (const auto& r : test::run_cells(bundled, cells, without)) views_without += r.views;
  INFO(views << " views with groups, " << views_without << " without");
  CHECK(views < views_without);
}

TEST_CASE(
    "session matrix under the original's noise, the breakfast worlds searched uninformed: every "
    "run succeeds (a found object at the border of a view is no miss of that view)",
    "[real][session][matrix][sensing]") {
  const test::BundledWorlds bundled(ASR_DATA_DIR);
  auto cells = original_noise_cells(
      bundled, [](const std::string& w) { return w == "scene_a" || w == "scene_b"; });
  REQUIRE(cells.size() == 20);
  for (auto& c : cells) c.informant = test::Informant::Uninformed;
  for (const auto& r : test::run_cells(bundled, cells)) {
    INFO(r.describe());
    CHECK(r.success());
    CHECK_FALSE(r.false_success());
  }
}
