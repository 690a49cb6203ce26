// Learning that survives ambiguous orientations: flipping references, rotation-invariant types.
#include <catch2/catch.hpp>
#include <random>

#include "engine/ism/orientation_stability.hpp"
#include "engine/ism/recognizer.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/scene/object_type.hpp"
#include "tests/support/prediction_accuracy.hpp"

using namespace asr;
using geometry::Pose;

namespace {

// Every prediction of every object dropped from snapshots 5, 25 and 45 back from the rest.
std::vector<double> errors(const scene::Demonstration& demo, const ism::TrainerParameters& p) {
  ism::RecognitionParameters r;
  r.rater = ism::Rater::Simple;
  std::vector<double> all;
  for (std::size_t t : {5u, 25u, 45u}) {
    for (const auto& d : test::leave_one_out(demo, t, p, r, 30, 1))
      all.insert(all.end(), d.errors_m.begin(), d.errors_m.end());
  }
  return all;
}

}  // namespace

TEST_CASE("a flipping object is measured as unstable and its flips are found",
          "[ism][orientation]") {
  const auto demo = test::flipping_jar(0.3, Eigen::Vector3d::UnitX(), 60, 3);
  std::map<std::string, ism::OrientationTrack> by_type;
  for (std::size_t t = 0; t < demo.snapshots.size(); ++t) {
    for (const auto& o : demo.snapshots[t]) {
      auto& tr = by_type[o.type];
      tr.poses.resize(demo.snapshots.size());
      tr.poses[t] = o.pose;
    }
  }
  std::vector<ism::OrientationTrack> tracks;
  std::vector<std::string> names;
  for (auto& [name, tr] : by_type) {
    names.push_back(name);
    tracks.push_back(tr);
  }
  const auto st = ism::analyse_orientations(tracks);
  for (std::size_t i = 0; i < names.size(); ++i) {
    INFO(names[i] << " spread " << geometry::rad_to_deg(st[i].spread_rad));
    if (names[i] == "Jar") {
      CHECK(st[i].spread_rad > geometry::deg_to_rad(90));
      CHECK(st[i].flipped_snapshots.size() > 10);
      // The unflip is the 180° turn about x.
      CHECK(geometry::angular_distance(
                st[i].unflip,
                Eigen::Quaterniond(Eigen::AngleAxisd(geometry::kPi, Eigen::Vector3d::UnitX()))) <
            geometry::deg_to_rad(5));
    } else {
      CHECK(st[i].spread_rad < geometry::deg_to_rad(10));
      CHECK(st[i].flipped_snapshots.empty());
    }
  }
}

TEST_CASE("a flipping reference does not poison predictions: they stay within 5 cm",
          "[ism][orientation]") {
  using Case = std::pair<double, Eigen::Vector3d>;
  for (const auto& [rate, axis] :
       {Case{0.45, Eigen::Vector3d::UnitZ()}, Case{0.2, Eigen::Vector3d::UnitX()},
        Case{0.45, Eigen::Vector3d(1, 1, 0).normalized()}}) {
    INFO("flip rate " << rate << " axis " << axis.transpose());
    const auto demo = test::flipping_jar(rate, axis, 60, 11);
    ism::TrainerParameters ours;
    std::vector<ism::TrackReport> report;
    const auto tree = ism::learn_tree(demo, ours, &report);
    for (const auto& [name, m] : tree.isms) CHECK(m.reference->type != "Jar");
    for (const auto& r : report) {
      INFO(r.key.type);
      CHECK((r.key.type == "Jar") == (r.orientation_spread_deg > 90));
      CHECK((r.key.type == "Jar") == (r.flips > 0));
    }
    const auto e = errors(demo, ours);
    REQUIRE(e.size() > 300);
    // The instance's reference is its best origin, within ρ of the others: a few predictions may
    // land farther than the noise, none beyond the bin diagonal.
    CHECK(test::fraction_within(e, 0.05) >= 0.97);
    CHECK(*std::max_element(e.begin(), e.end()) < 0.0866 + 0.01);
    // With the original reference rule the Jar is the reference and predictions scatter.
    ism::TrainerParameters original;
    original.reference_rule = ism::ReferenceRule::Original;
    original.orientation_breaks = false;
    bool jar_is_a_reference = false;
    for (const auto& [name, m] : ism::learn_tree(demo, original).isms)
      jar_is_a_reference = jar_is_a_reference || m.reference->type == "Jar";
    CHECK(jar_is_a_reference);
    const auto eo = errors(demo, original);
    INFO("within 5 cm: ours " << test::fraction_within(e, 0.05) << ", original "
                              << test::fraction_within(eo, 0.05));
    CHECK(test::fraction_within(eo, 0.05) < 0.9);
    // Unfolding the flips first is an option that keeps the predictions as accurate.
    ism::TrainerParameters unfold;
    unfold.unfold_flips = true;
    std::vector<ism::TrackReport> unfolded;
    ism::learn_tree(demo, unfold, &unfolded);
    for (const auto& r : unfolded) CHECK((r.key.type == "Jar") == (r.unfolded > 0));
    CHECK(test::fraction_within(errors(demo, unfold), 0.05) >= 0.97);
  }
}

TEST_CASE("rotation-invariant types match at any rotation about their axis", "[ism][orientation]") {
  // A cup (symmetric about its y axis, which points up here) beside a plate and a box; the
  // demonstration always shows the cup with the same twist.
  const Eigen::Quaterniond upright(Eigen::AngleAxisd(geometry::kPi / 2, Eigen::Vector3d::UnitX()));
  scene::Demonstration demo;
  demo.category = "table";
  std::mt19937_64 rng(5);
  for (int t = 0; t < 20; ++t) {
    demo.snapshots.push_back(
        {{"Cup", "", Pose({0.2, 0.1, 0.8}, upright * test::small_turn(rng, 0.01)), 1.0, 1.0},
         {"Plate", "", Pose({0.0, 0.0, 0.78}, Eigen::Quaterniond::Identity()), 1.0, 1.0},
         {"Box", "",
          Pose({-0.2, 0.2, 0.85},
               Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()))),
          1.0, 1.0}});
  }
  ism::TrainerParameters tp;
  tp.rotation_invariant_types = {"Cup"};
  const ism::Recognizer rec(ism::learn_tree(demo, tp));
  for (const auto& [name, m] : rec.tree().isms) CHECK(m.reference->type != "Cup");
  ism::RecognitionParameters invariant;
  invariant.rater = ism::Rater::Simple;
  invariant.rotation_invariant_types = {"Cup"};
  ism::RecognitionParameters plain = invariant;
  plain.rotation_invariant_types.clear();
  for (double twist_deg : {0.0, 35.0, 90.0, 170.0, -120.0}) {
    INFO("twist " << twist_deg);
    scene::Snapshot seen = demo.snapshots[3];
    // Turn the cup about its own symmetry axis.
    seen[0].pose.orientation =
        seen[0].pose.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(
                                       geometry::deg_to_rad(twist_deg), scene::kSymmetryAxis));
    const auto a = rec.recognize(seen, invariant);
    REQUIRE(!a.empty());
    CHECK(a.front().confidence == Approx(1.0).margin(1e-9));
    if (std::abs(twist_deg) > 45) {
      const auto b = rec.recognize(seen, plain);
      CHECK(b.front().confidence < 1.0 - 1e-6);  // without the flag the twist breaks the match
    }
  }
  // The cup's predicted orientation keeps its axis.
  const prediction::PosePredictor pred(rec.tree());
  scene::Snapshot rest = {demo.snapshots[3][1], demo.snapshots[3][2]};
  const auto inst = rec.recognize(rest, invariant);
  REQUIRE(!inst.empty());
  Rng r(1);
  std::vector<Pose> cups;
  pred.predict(inst.front().reference_pose, {"Cup", ""}, 20, r, cups);
  for (const auto& c : cups) {
    CHECK((c.position - Eigen::Vector3d(0.2, 0.1, 0.8)).norm() < 0.02);
    CHECK(geometry::angle_between(c.orientation * scene::kSymmetryAxis,
                                  upright * scene::kSymmetryAxis) < geometry::deg_to_rad(3));
  }
}
