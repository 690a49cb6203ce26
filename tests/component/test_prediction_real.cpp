// Pose prediction on the real asr-ros recordings and models.
#include <catch2/catch.hpp>
#include <random>

#include "engine/ism/recognizer.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/prediction/pose_predictor.hpp"
#include "engine/prediction/scene_sampler.hpp"
#include "tests/support/real_data.hpp"

using namespace asr;
using namespace asr::prediction;
using asr::test::load_dataset;
using asr::test::without;

namespace {

std::vector<BufferedInstance> buffer_of(const std::vector<ism::SceneInstance>& instances) {
  std::vector<BufferedInstance> out;
  for (const auto& i : instances) {
    if (!i.missing.empty())
      out.push_back({i.id, i.category, i.confidence, i.reference_pose, i.missing});
  }
  return out;
}

PredictionRound round_for(const ism::Recognizer& r, const PosePredictor& p,
                          const scene::Snapshot& input, int L, std::uint64_t seed = 1) {
  ism::RecognitionParameters rp;
  const auto buffer = buffer_of(r.recognize(input, rp));
  PredictionParameters pp;
  pp.seed = seed;
  return predict_round(buffer, {{r.tree().root, CategoryModel{&p, L}}}, {}, pp);
}

}  // namespace

TEST_CASE("breakfast scene_a: 3 of 4 objects predict the fourth where it was",
          "[real][prediction]") {
  const auto& d = load_dataset("recordings/breakfast_merge.sqlite");
  const auto& demo = d.demos.at("scene_a");
  for (int learned = 0; learned < 2; ++learned) {
    const ism::Recognizer r(learned ? ism::learn_tree(demo, {}) : d.imported.at("scene_a"),
                            learned ? ism::Compatibility::Spec : ism::Compatibility::AsrRos);
    const PosePredictor p(r.tree());
    for (std::size_t t = 0; t < demo.snapshots.size(); t += 3) {
      for (const auto& target : demo.snapshots[t]) {
        INFO((learned ? "learned" : "imported") << " snapshot " << t << " missing " << target.type);
        const auto round = round_for(r, p, without(demo.snapshots[t], target.type),
                                     static_cast<int>(demo.snapshots.size()));
        double best_pos = 1e9;
        bool close = false;
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        int n = 0;
        for (const auto& pr : round.predictions) {
          if (pr.type != target.type) continue;
          const double dp = (pr.pose.position - target.pose.position).norm();
          const double da =
              geometry::angular_distance(pr.pose.orientation, target.pose.orientation);
          best_pos = std::min(best_pos, dp);
          close = close || (dp < 0.02 && da < geometry::deg_to_rad(5.0));
          mean += pr.pose.position;
          ++n;
        }
        REQUIRE(n > 0);
        CHECK(close);
        CHECK((mean / n - target.pose.position).norm() < 0.05);
      }
    }
  }
}

TEST_CASE("smacks_throne: PlateDeep alone predicts CupPdV at a demonstrated relative pose",
          "[real][prediction]") {
  const auto& d = load_dataset("recordings/legacy/smacks_throne.sqlite");
  const auto& demo = d.demos.at("test");
  const ism::Recognizer r(d.imported.at("test"), ism::Compatibility::AsrRos);
  const PosePredictor p(r.tree());
  std::vector<geometry::Pose> relative;  // PlateDeep⁻¹ ∘ CupPdV per snapshot
  for (const auto& s : demo.snapshots) {
    const scene::ObjectObservation *plate = nullptr, *cup = nullptr;
    for (const auto& o : s) {
      if (o.type == "PlateDeep") plate = &o;
      if (o.type == "CupPdV" && o.instance_id == "054012012100") cup = &o;
    }
    if (plate && cup) relative.push_back(plate->pose.inverse().compose(cup->pose));
  }
  REQUIRE(relative.size() > 100);
  for (std::size_t t : {0u, 57u, 114u}) {
    scene::Snapshot input;
    for (const auto& o : demo.snapshots[t]) {
      if (o.type == "PlateDeep") input.push_back(o);
    }
    REQUIRE(input.size() == 1);
    const auto round = round_for(r, p, input, static_cast<int>(demo.snapshots.size()));
    bool found = false;
    for (const auto& pr : round.predictions) {
      if (pr.type != "CupPdV" || pr.instance_id != "054012012100") continue;
      const geometry::Pose rel = input[0].pose.inverse().compose(pr.pose);
      for (const auto& demo_rel : relative) {
        found = found || rel.is_approx(demo_rel, 0.003, geometry::deg_to_rad(5.0));
      }
    }
    CHECK(found);
  }
}

TEST_CASE("levels chain: the deepest leaf is predicted along the whole chain, linearly",
          "[real][prediction]") {
  const auto& d = load_dataset("recordings/legacy/levels.sqlite");
  const auto& tree = d.imported.at("pattern0");
  const PosePredictor p(tree);
  std::size_t deepest = 0;
  ism::MemberKey deepest_key;
  for (const auto& [key, n] : tree.leaf_occurrences()) {
    const auto* path = p.path(key);
    REQUIRE(path);
    if (path->size() > deepest) {
      deepest = path->size();
      deepest_key = key;
    }
  }
  CHECK(deepest == static_cast<std::size_t>(tree.height()) + 1);  // 17 ISMs from root to leaf
  Rng rng(5);
  for (const auto& [key, n] : tree.leaf_occurrences()) {
    std::vector<geometry::Pose> out;
    std::size_t compositions = 0;
    p.predict(geometry::Pose(), key, 50, rng, out, &compositions);
    CHECK(out.size() == 50);
    CHECK(compositions == 50 * p.path(key)->size());  // O(l·n_P)
  }
}

TEST_CASE("predictions move with a rigid transform of the instances (same seed)",
          "[real][prediction][property]") {
  const auto& d = load_dataset("recordings/breakfast_merge.sqlite");
  const auto& demo = d.demos.at("scene_b");
  const ism::Recognizer r(ism::learn_tree(demo, {}));
  const PosePredictor p(r.tree());
  const auto buffer = buffer_of(r.recognize(without(demo.snapshots[4], "Cup"), {}));
  REQUIRE(!buffer.empty());
  std::mt19937_64 g(8);
  std::uniform_real_distribution<double> u(-5, 5);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 10; ++trial) {
    const geometry::Pose T(Eigen::Vector3d(u(g), u(g), u(g)),
                           Eigen::Quaterniond(n(g), n(g), n(g), n(g)).normalized());
    auto moved = buffer;
    for (auto& b : moved) b.reference = T.compose(b.reference);
    const std::map<std::string, CategoryModel> models = {{"scene_b", {&p, 20}}};
    const auto a = predict_round(buffer, models, {}, {});
    const auto b = predict_round(moved, models, {}, {});
    REQUIRE(a.predictions.size() == b.predictions.size());
    for (std::size_t i = 0; i < a.predictions.size(); ++i) {
      CHECK(b.predictions[i].pose.is_approx(T.compose(a.predictions[i].pose), 1e-9, 1e-9));
    }
  }
}
