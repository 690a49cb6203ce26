#include <catch2/catch.hpp>
#include <random>
#include <set>

#include "engine/common/error.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/ism/vote_math.hpp"
#include "engine/prediction/pose_predictor.hpp"
#include "engine/prediction/scene_sampler.hpp"

using namespace asr;
using namespace asr::prediction;
using geometry::Pose;
using ism::MemberKey;

namespace {

ism::Vote vote_between(const Pose& member, const Pose& ref, int t) {
  return ism::make_vote(member, ref, t);
}

Pose pose_at(double x, double y, double z, double yaw) {
  return Pose(Eigen::Vector3d(x, y, z),
              Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())));
}

// root has Cup directly and (deep) via sub_a → sub_b; also Plate at depth 3.
ism::IsmTree branching_tree() {
  ism::IsmTree t;
  t.root = "s";
  auto add = [&](const std::string& ism, const MemberKey& k, const Pose& member) {
    auto& m = t.isms[ism];
    m.name = ism;
    m.expected_max_weight = 1;
    m.votes[k].push_back(vote_between(member, Pose(), 0));
  };
  add("s", {"s_sub0", ""}, pose_at(0.1, 0, 0, 0));
  add("s", {"s_sub1", ""}, pose_at(0.2, 0, 0, 0));
  add("s_sub0", {"s_sub2", ""}, pose_at(0.0, 0.1, 0, 0.1));
  add("s_sub2", {"Plate", ""}, pose_at(0.0, 0.0, 0.1, 0.2));
  add("s_sub2", {"Fork", ""}, pose_at(0.3, 0.0, 0.1, 0.2));
  add("s_sub1", {"Plate", ""}, pose_at(0.5, 0.5, 0, 0));
  add("s_sub1", {"Knife", ""}, pose_at(0.4, 0.5, 0, 0));
  add("s", {"Cup", ""}, pose_at(0.0, 0.0, 0, 0));
  return t;
}

BufferedInstance instance(const std::string& id, const std::string& cat, double c,
                          std::vector<MemberKey> missing = {{"Plate", ""}}) {
  return BufferedInstance{id, cat, c, Pose(), std::move(missing)};
}

}  // namespace

TEST_CASE("paths are breadth-first shortest, not depth-first", "[prediction]") {
  const auto tree = branching_tree();
  ism::validate_tree(tree);
  const PosePredictor p(tree);
  // Plate is at depth 3 under s_sub0 (first subtree) and at depth 2 under s_sub1.
  const auto* plate = p.path({"Plate", ""});
  REQUIRE(plate);
  CHECK(plate->size() == 2);
  CHECK(plate->front().ism == "s");
  CHECK(plate->front().followed.type == "s_sub1");
  CHECK(p.path({"Fork", ""})->size() == 3);
  CHECK(p.path({"Cup", ""})->size() == 1);
  CHECK(p.path({"Spoon", ""}) == nullptr);
}

TEST_CASE("star ISM: every prediction is T_F composed with a stored vote", "[prediction]") {
  ism::IsmTree t;
  t.root = "star";
  auto& m = t.isms["star"];
  m.name = "star";
  m.expected_max_weight = 2;
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Pose> demonstrated;
  for (int i = 0; i < 12; ++i) {
    const Pose ref = pose_at(u(g), u(g), u(g), u(g));
    const Pose cup = pose_at(u(g), u(g), u(g), u(g));
    m.votes[{"Ref", ""}].push_back(ism::make_vote(ref, ref, i));
    m.votes[{"Cup", ""}].push_back(ism::make_vote(cup, ref, i));
    demonstrated.push_back(ref.inverse().compose(cup));
  }
  const PosePredictor p(t);
  const Pose T_F = pose_at(2.0, -1.0, 0.5, 1.2);
  Rng rng(7);
  std::vector<Pose> out;
  std::size_t compositions = 0;
  p.predict(T_F, {"Cup", ""}, 200, rng, out, &compositions);
  REQUIRE(out.size() == 200);
  CHECK(compositions == 200);
  for (const auto& pred : out) {
    bool match = false;
    for (const auto& rel : demonstrated)
      match = match || pred.is_approx(T_F.compose(rel), 1e-9, 1e-9);
    CHECK(match);
  }
}

TEST_CASE("sampling draws in proportion to confidence (chi-square)", "[prediction][sampling]") {
  const std::vector<double> c = {0.1, 0.2, 0.3, 0.15, 0.25};
  std::vector<BufferedInstance> buffer;
  for (std::size_t i = 0; i < c.size(); ++i)
    buffer.push_back(instance("i" + std::to_string(i), "A", c[i]));
  Rng rng(42);
  const int n = 100000;
  const auto s = sample_instances(buffer, n, true, rng);
  REQUIRE(s.draws.size() == static_cast<std::size_t>(n));
  std::vector<int> counts(c.size());
  for (auto d : s.draws) ++counts[d];
  double chi2 = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double expected = n * c[i] / 1.0;
    chi2 += (counts[i] - expected) * (counts[i] - expected) / expected;
  }
  CHECK(chi2 < 18.47);  // df = 4, p = 0.001
  // Zero confidences: uniform.
  std::vector<BufferedInstance> zeros = {instance("a", "A", 0), instance("b", "A", 0)};
  const auto z = sample_instances(zeros, 1000, true, rng);
  const auto a = std::count(z.draws.begin(), z.draws.end(), 0u);
  CHECK(a > 400);
  CHECK(a < 600);
}

TEST_CASE("preselection keeps the m best per category", "[prediction][sampling]") {
  std::vector<BufferedInstance> buffer = {instance("a1", "A", 0.9), instance("a2", "A", 0.5),
                                          instance("a3", "A", 0.7), instance("b1", "B", 0.1),
                                          instance("b2", "B", 0.8)};
  Rng rng(1);
  const auto s = sample_instances(buffer, 10, true, rng);
  std::set<std::string> kept;
  for (auto i : s.preselected) kept.insert(buffer[i].id);
  CHECK(kept == std::set<std::string>{"a1", "a3", "b1", "b2"});
  const auto all = sample_instances(buffer, 10, false, rng);
  CHECK(all.preselected.size() == 5);
}

TEST_CASE("a round removes the drawn instances, the next round uses the rest",
          "[prediction][sampling]") {
  const auto tree = branching_tree();
  const PosePredictor p(tree);
  std::map<std::string, CategoryModel> models = {{"s", {&p, 12}}};
  std::vector<BufferedInstance> buffer;
  for (int i = 0; i < 30; ++i)
    buffer.push_back(instance("id" + std::to_string(i), "s", 0.1 + 0.01 * i));
  PredictionParameters params;
  params.sample_size = 5;
  const auto r1 = predict_round(buffer, models, {}, params);
  std::set<std::string> drawn1;
  int draws = 0;
  for (const auto& [i, n] : r1.drawn) {
    drawn1.insert(buffer[i].id);
    draws += n;
  }
  CHECK(draws == 5);
  CHECK(r1.remaining.size() + r1.drawn.size() == buffer.size());
  std::vector<BufferedInstance> rest;
  for (auto i : r1.remaining) rest.push_back(buffer[i]);
  const auto r2 = predict_round(rest, models, {}, params);
  for (const auto& [i, n] : r2.drawn) CHECK(drawn1.count(rest[i].id) == 0);
  // n_P = ⌈L/k⌉ per draw and missing object: Σ over draws ≥ L.
  CHECK(r1.predictions.size() == 5 * static_cast<std::size_t>(std::ceil(12.0 / 5)));
  CHECK(r1.predictions.size() >= 12);
  for (const auto& pr : r1.predictions) {
    CHECK(pr.type == "Plate");
    CHECK(pr.path_length == 2);
    CHECK(drawn1.count(pr.source_instance) == 1);
  }
}

TEST_CASE("rounds are deterministic, empty and complete buffers give no predictions",
          "[prediction]") {
  const auto tree = branching_tree();
  const PosePredictor p(tree);
  std::map<std::string, CategoryModel> models = {{"s", {&p, 10}}};
  std::vector<BufferedInstance> buffer = {instance("a", "s", 0.4, {{"Plate", ""}, {"Fork", ""}}),
                                          instance("b", "s", 0.6)};
  PredictionParameters params;
  params.seed = 99;
  const auto a = predict_round(buffer, models, {{"Plate", {Eigen::Vector3d(0, 0, -1)}}}, params);
  const auto b = predict_round(buffer, models, {{"Plate", {Eigen::Vector3d(0, 0, -1)}}}, params);
  REQUIRE(a.predictions.size() == b.predictions.size());
  for (std::size_t i = 0; i < a.predictions.size(); ++i) {
    CHECK(a.predictions[i].pose.is_approx(b.predictions[i].pose, 0.0, 0.0));
    CHECK(a.predictions[i].source_instance == b.predictions[i].source_instance);
    if (a.predictions[i].type == "Plate") {
      REQUIRE(a.predictions[i].lines_of_sight.size() == 1);
      CHECK(a.predictions[i].lines_of_sight[0].active);
      CHECK((a.predictions[i].lines_of_sight[0].direction -
             a.predictions[i].pose.orientation * Eigen::Vector3d(0, 0, -1))
                .norm() < 1e-12);
    }
  }
  CHECK(predict_round({}, models, {}, params).predictions.empty());
  std::vector<BufferedInstance> complete = {instance("c", "s", 1.0, {})};
  CHECK(predict_round(complete, models, {}, params).predictions.empty());
  PredictionParameters bad;
  bad.sample_size = 0;
  CHECK_THROWS_AS(predict_round(buffer, models, {}, bad), InvalidArgument);
}
