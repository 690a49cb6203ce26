// Learning and recognition on synthetic demonstrations (real data: tests/component/).
#include <catch2/catch.hpp>
#include <random>

#include "engine/common/error.hpp"
#include "engine/ism/recognizer.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/ism/vote_math.hpp"

using namespace asr;
using namespace asr::ism;
using geometry::Pose;

namespace {

Eigen::Quaterniond random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}

Pose random_pose(std::mt19937_64& rng, double extent = 2.0) {
  std::uniform_real_distribution<double> u(-extent, extent);
  return Pose(Eigen::Vector3d(u(rng), u(rng), u(rng)), random_rotation(rng));
}

Pose jitter(const Pose& p, std::mt19937_64& rng, double pos, double rot) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  return Pose(p.position + pos * Eigen::Vector3d(n(rng), n(rng), n(rng)),
              p.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(rot * n(rng), axis)));
}

// A table scene: `n` objects placed rigidly relative to a moving scene frame, with small
// per-snapshot noise (σ `pos_noise` m, `rot_noise` rad).
scene::Demonstration rigid_demo(const std::string& category, int n, int snapshots,
                                std::uint64_t seed, double pos_noise = 0.002,
                                double rot_noise = 0.005) {
  std::mt19937_64 rng(seed);
  std::vector<Pose> relative;
  for (int i = 0; i < n; ++i) relative.push_back(random_pose(rng, 0.4));
  scene::Demonstration d;
  d.category = category;
  for (int t = 0; t < snapshots; ++t) {
    const Pose frame(Eigen::Vector3d(0.01 * t, 0.0, 0.0),
                     Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * t, Eigen::Vector3d::UnitZ())));
    scene::Snapshot s;
    for (int i = 0; i < n; ++i) {
      scene::ObjectObservation o;
      o.type = "Obj" + std::to_string(i);
      o.instance_id = "id" + std::to_string(i);
      o.pose = jitter(frame.compose(relative[i]), rng, pos_noise, rot_noise);
      s.push_back(o);
    }
    d.snapshots.push_back(s);
  }
  return d;
}

// A reference object, a second one 0.8 m from it turning by σ `turn` rad from snapshot to
// snapshot about the line between them (so that its votes put the reference at one place, in
// many orientations), and `far` static objects 1–1.5 m away.
scene::Demonstration turning_demo(int far, int snapshots, double turn, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Pose> relative{Pose(Eigen::Vector3d::Zero(), random_rotation(rng)),
                             Pose(Eigen::Vector3d(0.8, 0.0, 0.0), random_rotation(rng))};
  for (int i = 0; i < far; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), 0.3 * u(rng)).normalized();
    relative.emplace_back((1.0 + 0.25 * (u(rng) + 1.0)) * dir, random_rotation(rng));
  }
  scene::Demonstration d;
  d.category = "turning";
  for (int t = 0; t < snapshots; ++t) {
    scene::Snapshot s;
    for (std::size_t i = 0; i < relative.size(); ++i) {
      scene::ObjectObservation o;
      o.type = "Obj" + std::to_string(i);
      o.instance_id = "id" + std::to_string(i);
      o.pose = relative[i];
      if (i == 1) {
        o.pose.orientation =
            Eigen::Quaterniond(Eigen::AngleAxisd(turn * n(rng), Eigen::Vector3d::UnitX())) *
            o.pose.orientation;
      }
      s.push_back(o);
    }
    d.snapshots.push_back(s);
  }
  return d;
}

std::vector<scene::ObjectObservation> transformed(const std::vector<scene::ObjectObservation>& in,
                                                  const Pose& T) {
  auto out = in;
  for (auto& o : out) o.pose = T.compose(o.pose);
  return out;
}

double best(const std::vector<SceneInstance>& r) {
  return r.empty() ? 0.0 : r.front().confidence;
}

RecognitionParameters simple() {
  RecognitionParameters p;
  p.rater = Rater::Simple;
  return p;
}

}  // namespace

TEST_CASE("votes reproduce the reference and back-project the member", "[ism][votes]") {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 500; ++i) {
    const Pose member = random_pose(rng), ref = random_pose(rng);
    const Vote v = make_vote(member, ref, 3);
    CHECK(v.radius == Approx((ref.position - member.position).norm()));
    CHECK(voted_reference(member, v).is_approx(ref, 1e-9, 1e-9));
    CHECK(predicted_member(ref, v).is_approx(member, 1e-9, 1e-9));
  }
  const Pose p = random_pose(rng);
  const Vote self = make_vote(p, p, 0);
  CHECK(self.radius == 0.0);
  CHECK(self.is_self_vote());
}

TEST_CASE("a rigidly coupled pair forms the sub-ISM, the third object stays at the root",
          "[ism][learn]") {
  std::mt19937_64 rng(5);
  scene::Demonstration d;
  d.category = "scene";
  const Pose rel(Eigen::Vector3d(0.2, 0.1, 0.0),
                 Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())));
  for (int t = 0; t < 30; ++t) {
    const Pose a = random_pose(rng, 1.0);
    scene::Snapshot s(3);
    s[0].type = "A";
    s[0].pose = a;
    s[1].type = "B";
    s[1].pose = a.compose(rel);
    s[2].type = "C";
    s[2].pose = random_pose(rng, 1.0);  // moves independently
    d.snapshots.push_back(s);
  }
  const IsmTree t = learn_tree(d, {});
  REQUIRE(t.isms.size() == 2);
  const Ism& sub = t.isms.at("scene_sub0");
  CHECK(sub.votes.count({"A", ""}) == 1);
  CHECK(sub.votes.count({"B", ""}) == 1);
  CHECK(t.root_ism().votes.count({"scene_sub0", ""}) == 1);
  CHECK(t.root_ism().votes.count({"C", ""}) == 1);
  CHECK(t.root_ism().expected_max_weight == 3);  // E(root) = leaf occurrences
  for (const auto& [key, votes] : sub.votes) CHECK(votes.size() == 30);
  TrainerParameters star;
  star.use_clustering = false;
  CHECK(learn_tree(d, star).isms.size() == 1);
}

TEST_CASE("learning is deterministic and names sub-ISMs <category>_sub<k>", "[ism][learn]") {
  const auto d = rigid_demo("table", 6, 25, 1);
  const IsmTree a = learn_tree(d, {});
  const IsmTree b = learn_tree(d, {});
  REQUIRE(a.isms.size() == b.isms.size());
  int leaves = 0;
  for (const auto& [name, m] : a.isms) {
    CHECK((name == "table" || name.rfind("table_sub", 0) == 0));
    const Ism& other = b.isms.at(name);
    CHECK(other.expected_max_weight == m.expected_max_weight);
    for (const auto& [key, votes] : m.votes) {
      REQUIRE(other.votes.at(key).size() == votes.size());
      for (std::size_t i = 0; i < votes.size(); ++i)
        CHECK(other.votes.at(key)[i].radius == votes[i].radius);
      if (!a.is_virtual(key)) ++leaves;
    }
  }
  CHECK(leaves == 6);  // every object is a leaf somewhere
  CHECK(a.root_ism().expected_max_weight == 6);
}

TEST_CASE("learning rejects bad parameters and empty demonstrations", "[ism][learn]") {
  const auto d = rigid_demo("table", 3, 5, 2);
  TrainerParameters p;
  p.together_ratio = 1.5;
  CHECK_THROWS_AS(learn_tree(d, p), InvalidArgument);
  p = {};
  p.skips = -1;
  CHECK_THROWS_AS(learn_tree(d, p), InvalidArgument);
  scene::Demonstration empty;
  empty.category = "table";
  empty.snapshots.resize(3);
  CHECK_THROWS_AS(learn_tree(empty, {}), Conflict);
}

TEST_CASE("training snapshots are recognized with confidence 1, a missing object costs its share",
          "[ism][recognize]") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto d = rigid_demo("table", 5, 20, seed);
    const Recognizer r(learn_tree(d, {}));
    const int E = r.tree().root_ism().expected_max_weight;
    for (std::size_t t = 0; t < d.snapshots.size(); t += 4) {
      for (auto rater : {Rater::Simple, Rater::Apo}) {
        RecognitionParameters p;
        p.rater = rater;
        CHECK(best(r.recognize(d.snapshots[t], p)) == Approx(1.0).margin(1e-6));
      }
      for (std::size_t drop = 0; drop < d.snapshots[t].size(); ++drop) {
        auto partial = d.snapshots[t];
        partial.erase(partial.begin() + static_cast<long>(drop));
        const double expected = 1.0 - 1.0 / E;  // every object is one leaf occurrence, weight 1
        CHECK(best(r.recognize(partial, simple())) == Approx(expected).margin(1e-9));
      }
    }
  }
}

TEST_CASE("recognition is invariant under rigid transforms and input order",
          "[ism][recognize][property]") {
  const auto d = rigid_demo("table", 5, 20, 9);
  const Recognizer r(learn_tree(d, {}));
  std::mt19937_64 rng(1234);
  for (int trial = 0; trial < 40; ++trial) {
    auto input = d.snapshots[static_cast<std::size_t>(trial) % d.snapshots.size()];
    if (trial % 2) input.erase(input.begin() + trial % 5);
    const Pose T = random_pose(rng, 10.0);
    for (auto rater : {Rater::Simple, Rater::Apo}) {
      RecognitionParameters p;
      p.rater = rater;
      const auto a = r.recognize(input, p);
      const auto b = r.recognize(transformed(input, T), p);
      auto shuffled = input;
      std::shuffle(shuffled.begin(), shuffled.end(), rng);
      const auto c = r.recognize(shuffled, p);
      REQUIRE(!a.empty());
      REQUIRE(!b.empty());
      REQUIRE(c.size() == a.size());
      // Sub-ISM results are one per bin, so under APO a partial input's best confidence may
      // move slightly with the bin borders; Simple ratings and full snapshots are exact.
      const double tol = (rater == Rater::Apo && trial % 2) ? 1e-3 : 1e-9;
      CHECK(b.front().confidence == Approx(a.front().confidence).margin(tol));
      // The best reference pose moves with the input (APO tells hypotheses apart; the Simple
      // rater rates every hypothesis within the tolerances alike).
      if (trial % 2 == 0 && rater == Rater::Apo)
        CHECK(b.front().reference_pose.is_approx(T.compose(a.front().reference_pose), 0.02, 0.05));
      for (std::size_t i = 0; i < a.size(); ++i) {
        CHECK(c[i].confidence == a[i].confidence);
        CHECK(c[i].reference_pose.is_approx(a[i].reference_pose, 0.0, 0.0));
      }
    }
  }
}

TEST_CASE("unrelated or scattered objects give low confidence, no objects give no instances",
          "[ism][recognize]") {
  const auto d = rigid_demo("table", 6, 20, 4);
  const Recognizer r(learn_tree(d, {}));
  std::mt19937_64 rng(77);
  for (int trial = 0; trial < 10; ++trial) {
    auto scattered = d.snapshots[0];
    for (auto& o : scattered) o.pose = random_pose(rng, 3.0);
    CHECK(best(r.recognize(scattered, simple())) <= 2.0 / 6.0 + 1e-9);
  }
  std::vector<scene::ObjectObservation> other(3);
  for (auto& o : other) {
    o.type = "Unrelated";
    o.pose = random_pose(rng);
  }
  CHECK(r.recognize(other, simple()).empty());
  CHECK_FALSE(r.is_relevant(other));
  CHECK(r.recognize({}, simple()).empty());
}

TEST_CASE("instances report matched, missing and sub-instances, weight = c·E", "[ism][recognize]") {
  const auto d = rigid_demo("table", 4, 20, 6);
  const Recognizer r(learn_tree(d, {}));
  auto input = d.snapshots[3];
  const auto dropped = input.back();
  input.pop_back();
  const auto res = r.recognize(input, simple());
  REQUIRE(!res.empty());
  const auto& top = res.front();
  CHECK_FALSE(top.complete);
  REQUIRE(top.missing.size() == 1);
  CHECK(top.missing[0].type == dropped.type);
  CHECK(top.objects.size() == 3);
  CHECK(top.weight == Approx(top.confidence * r.tree().root_ism().expected_max_weight));
  std::function<void(const SceneInstance&)> check_sub = [&](const SceneInstance& s) {
    CHECK(s.weight == Approx(s.confidence * r.tree().isms.at(s.category).expected_max_weight));
    for (const auto& c : s.sub_instances) check_sub(c);
  };
  check_sub(top);
  const auto full = r.recognize(d.snapshots[3], simple());
  CHECK(full.front().complete);
  CHECK(full.front().missing.empty());
}

TEST_CASE("recognition parameters are validated", "[ism][recognize]") {
  const auto d = rigid_demo("table", 3, 5, 8);
  const Recognizer r(learn_tree(d, {}));
  RecognitionParameters p;
  p.bin_size_m = 0.0;
  CHECK_THROWS_AS(r.recognize(d.snapshots[0], p), InvalidArgument);
  p.bin_size_m = std::nan("");
  CHECK_THROWS_AS(r.recognize(d.snapshots[0], p), InvalidArgument);
  p = {};
  p.max_projection_angle_deg = -1;
  CHECK_THROWS_AS(r.recognize(d.snapshots[0], p), InvalidArgument);
  p = {};
  p.min_confidence = 2;
  CHECK_THROWS_AS(r.recognize(d.snapshots[0], p), InvalidArgument);
}

namespace {
// Recognizes `input` with the bounds and by brute force, under both raters: the same instances
// (value ids, confidences, matched objects), never more support tests. The instances found.
std::size_t check_bounded_equals_brute_force(const Recognizer& r,
                                             const std::vector<scene::ObjectObservation>& input) {
  std::size_t instances = 0;
  for (auto rater : {Rater::Simple, Rater::Apo}) {
    RecognitionParameters fast;
    fast.rater = rater;
    RecognitionParameters brute = fast;
    brute.exhaustive = true;
    RecognitionStats fs, bs;
    const auto a = r.recognize(input, fast, &fs);
    const auto e = r.recognize(input, brute, &bs);
    INFO("apo " << (rater == Rater::Apo));
    REQUIRE(a.size() == e.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      CHECK(a[i].id == e[i].id);
      CHECK(a[i].confidence == e[i].confidence);
      CHECK(a[i].objects.size() == e[i].objects.size());
    }
    CHECK(fs.support_tests <= bs.support_tests);
    instances += a.size();
  }
  return instances;
}
}  // namespace

TEST_CASE("origins bounded together give what brute force gives, when a key's votes spread",
          "[ism][recognize][property][exhaustive]") {
  // Demonstrations that wobble (σ 6 mm, 0.04 rad per snapshot) spread a source's votes for one
  // key over millimetres and degrees: the origins of a bin that the search bounds together (one
  // key, one source, within 1 cm and a turn of the first) differ, and a group of votes that
  // supports one of them may miss the first by more than the neighbourhood. Inputs as noisy as
  // ρ: the instances must come out bit for bit as without any bound.
  std::mt19937_64 rng(91);
  std::size_t instances = 0;
  for (int scene = 0; scene < 8; ++scene) {
    const auto d = rigid_demo("table", 4 + scene % 3, 30, 300 + static_cast<std::uint64_t>(scene),
                              0.006, 0.04);
    const IsmTree tree = learn_tree(d, {});
    for (auto compat : {Compatibility::Spec, Compatibility::AsrRos}) {
      const Recognizer r(tree, compat);
      for (int trial = 0; trial < 5; ++trial) {
        const Pose T = random_pose(rng, 3.0);
        std::vector<scene::ObjectObservation> input;
        for (const auto& o : d.snapshots[static_cast<std::size_t>(5 * trial)]) {
          auto copy = o;
          copy.pose = jitter(T.compose(o.pose), rng, 0.02 + 0.01 * trial, 0.03 * trial);
          input.push_back(copy);
        }
        INFO("scene " << scene << " trial " << trial << " asr-ros "
                      << (compat == Compatibility::AsrRos));
        instances += check_bounded_equals_brute_force(r, input);
      }
    }
  }
  CHECK(instances > 0);
}

TEST_CASE("origins bounded together give what brute force gives, when a near object turns",
          "[ism][recognize][property][exhaustive]") {
  // The turning object's origins lie at one place in many orientations, so the search bounds
  // them together; the far objects' back-projections from them swing by the turn times their
  // distance, more than the neighbourhood: the same instances as without any bound.
  std::mt19937_64 rng(5);
  std::size_t instances = 0;
  for (int scene = 0; scene < 10; ++scene) {
    const auto d = turning_demo(2 + scene % 3, 40, 0.03 + 0.005 * scene,
                                700 + static_cast<std::uint64_t>(scene));
    TrainerParameters star;  // one ISM: the far objects support the turning one's origins
    star.use_clustering = false;
    const IsmTree tree = learn_tree(d, star);
    for (auto compat : {Compatibility::Spec, Compatibility::AsrRos}) {
      const Recognizer r(tree, compat);
      for (int trial = 0; trial < 8; ++trial) {
        const Pose T = random_pose(rng, 3.0);
        std::vector<scene::ObjectObservation> input;
        for (const auto& o : d.snapshots[static_cast<std::size_t>(5 * trial)])
          input.push_back({o.type, o.instance_id, jitter(T.compose(o.pose), rng, 0.04, 0.05)});
        INFO("scene " << scene << " trial " << trial << " asr-ros "
                      << (compat == Compatibility::AsrRos));
        instances += check_bounded_equals_brute_force(r, input);
      }
    }
  }
  CHECK(instances > 0);
}

TEST_CASE("origin clusters that must forget what they found give the same instances",
          "[ism][recognize][property]") {
  // With room for 8 kept groups per bin, clusters forget and narrow again all the time.
  std::mt19937_64 rng(13);
  std::size_t instances = 0;
  for (int scene = 0; scene < 4; ++scene) {
    const auto d = rigid_demo("table", 5, 30, 500 + static_cast<std::uint64_t>(scene), 0.006, 0.04);
    const Recognizer r(learn_tree(d, {}));
    for (int trial = 0; trial < 4; ++trial) {
      const Pose T = random_pose(rng, 3.0);
      std::vector<scene::ObjectObservation> input;
      for (const auto& o : d.snapshots[static_cast<std::size_t>(7 * trial)])
        input.push_back({o.type, "", jitter(T.compose(o.pose), rng, 0.03, 0.05)});
      RecognitionParameters roomy = simple(), tight = simple();
      tight.max_kept_groups = 8;
      const auto a = r.recognize(input, roomy);
      const auto e = r.recognize(input, tight);
      INFO("scene " << scene << " trial " << trial);
      REQUIRE(a.size() == e.size());
      for (std::size_t i = 0; i < a.size(); ++i) {
        CHECK(a[i].id == e[i].id);
        CHECK(a[i].confidence == e[i].confidence);
      }
      instances += a.size();
    }
  }
  CHECK(instances > 0);
}

TEST_CASE("the bounded accumulator gives what brute force gives, on noisy cluttered inputs",
          "[ism][recognize][property][exhaustive]") {
  // Noise of the order of the neighbourhood radius puts votes on both sides of every test the
  // bounds skip (boxes of a source's votes, a key's reach from one origin): the instances, their
  // confidences, poses and matched objects must come out bit for bit as without any bound.
  std::mt19937_64 rng(77);
  for (int scene = 0; scene < 6; ++scene) {
    const auto d = rigid_demo("table", 4 + scene % 3, 12, 100 + static_cast<std::uint64_t>(scene));
    const IsmTree tree = learn_tree(d, {});
    for (auto compat : {Compatibility::Spec, Compatibility::AsrRos}) {
      const Recognizer r(tree, compat);
      for (int trial = 0; trial < 6; ++trial) {
        const Pose T = random_pose(rng, 3.0);
        std::vector<scene::ObjectObservation> input;
        for (const auto& o : d.snapshots[static_cast<std::size_t>(trial)]) {
          if ((trial + input.size()) % 4 == 3) continue;  // some objects missing
          auto copy = o;
          copy.pose = jitter(T.compose(o.pose), rng, 0.03 + 0.01 * trial, 0.05 * trial);
          input.push_back(copy);
          if (trial % 2) {  // a second object of the type nearby, without an id
            auto other = copy;
            other.instance_id.clear();
            other.pose = jitter(copy.pose, rng, 0.06, 0.3);
            input.push_back(other);
          }
        }
        INFO("scene " << scene << " trial " << trial << " asr-ros "
                      << (compat == Compatibility::AsrRos));
        check_bounded_equals_brute_force(r, input);
      }
    }
  }
}
