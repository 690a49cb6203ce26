// Learning and recognition on the real asr-ros recordings and models (data/asr-ros).
#include <algorithm>
#include <catch2/catch.hpp>
#include <map>
#include <random>
#include <set>

#include "engine/ism/recognizer.hpp"
#include "engine/ism/trainer.hpp"
#include "engine/ism/vote_math.hpp"
#include "storage/database.hpp"
#include "storage/import/importers.hpp"
#include "storage/model_store.hpp"
#include "storage/scene_store.hpp"
#include "tests/support/real_data.hpp"
#include "tests/support/temp_dir.hpp"

using namespace asr;
using namespace asr::ism;
using asr::test::asr_ros_data;

namespace {

using asr::test::without;

const asr::test::Dataset& load(const std::string& relative) {
  return asr::test::load_dataset(relative);
}

double best_of(const Recognizer& r, const scene::Snapshot& s, Rater rater) {
  RecognitionParameters p;
  p.rater = rater;
  const auto res = r.recognize(s, p);
  return res.empty() ? 0.0 : res.front().confidence;
}

geometry::Pose random_transform(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  return geometry::Pose(Eigen::Vector3d(u(rng), u(rng), u(rng)),
                        Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized());
}

}  // namespace

TEST_CASE("breakfast_merge: learned models recognize every training snapshot with 1.0",
          "[real][breakfast]") {
  const auto& d = load("recordings/breakfast_merge.sqlite");
  for (const std::string cat : {"scene_a", "scene_b"}) {
    const auto& demo = d.demos.at(cat);
    const Recognizer r(learn_tree(demo, {}));
    const auto& root = r.tree().root_ism();
    const auto leaves = r.tree().leaf_occurrences();
    for (std::size_t t = 0; t < demo.snapshots.size(); ++t) {
      CHECK(best_of(r, demo.snapshots[t], Rater::Simple) == Approx(1.0).margin(1e-6));
      CHECK(best_of(r, demo.snapshots[t], Rater::Apo) == Approx(1.0).margin(1e-6));
      // Removing one object lowers the confidence by its share w·n/E (Simple rater).
      for (const auto& o : demo.snapshots[t]) {
        const int n = leaves.at(MemberKey{o.type, o.instance_id});
        const double expected = 1.0 - o.weight * n / root.expected_max_weight;
        CHECK(best_of(r, without(demo.snapshots[t], o.type), Rater::Simple) ==
              Approx(expected).margin(1e-6));
      }
    }
  }
}

TEST_CASE("breakfast_merge: the other category's snapshots score low", "[real][breakfast]") {
  const auto& d = load("recordings/breakfast_merge.sqlite");
  const Recognizer a(learn_tree(d.demos.at("scene_a"), {}));
  for (const auto& s : d.demos.at("scene_b").snapshots) {
    CHECK(best_of(a, s, Rater::Simple) < 0.99);
  }
}

TEST_CASE("breakfast_merge: stored votes are what the vote formulas give",
          "[real][breakfast][votes]") {
  // ALGORITHMS.md §14: every vote, recomputed from its trackIndex snapshot and the stored
  // reference, matches radius and quaternions up to sign.
  const auto& d = load("recordings/breakfast_merge.sqlite");
  int checked = 0;
  for (const auto& [cat, tree] : d.imported) {
    const auto& demo = d.demos.at(cat);
    const Ism& m = tree.root_ism();
    REQUIRE(m.reference);
    for (const auto& [key, votes] : m.votes) {
      for (const auto& v : votes) {
        const auto& snap = demo.snapshots.at(static_cast<std::size_t>(v.snapshot_index));
        const scene::ObjectObservation* member = nullptr;
        const scene::ObjectObservation* ref = nullptr;
        for (const auto& o : snap) {
          if (o.type == key.type && o.instance_id == key.instance_id) member = &o;
          if (o.type == m.reference->type && o.instance_id == m.reference->instance_id) ref = &o;
        }
        REQUIRE(member);
        REQUIRE(ref);
        const Vote mine = make_vote(member->pose, ref->pose, v.snapshot_index);
        CHECK(mine.radius == Approx(v.radius).margin(1e-6));
        CHECK(geometry::angular_distance(mine.o2r_rot, v.o2r_rot) < 1e-5);
        CHECK(geometry::angular_distance(mine.r2o_rot, v.r2o_rot) < 1e-5);
        if (v.radius > 1e-6) {
          // Directions are defined up to the twist about the direction itself.
          const Eigen::Vector3d ex = Eigen::Vector3d::UnitX();
          CHECK(((mine.o2r_dir * ex) - (v.o2r_dir * ex)).norm() < 1e-5);
          CHECK(((mine.r2o_dir * ex) - (v.r2o_dir * ex)).norm() < 1e-5);
        }
        ++checked;
      }
    }
  }
  CHECK(checked == 180);
}

TEST_CASE("story_1: imported asr-ros models recognize full snapshots with 1.0", "[real][story_1]") {
  const auto& d = load("recordings/story_1.sqlite");
  REQUIRE(d.imported.size() == 4);
  for (const auto& [cat, tree] : d.imported) {
    const Recognizer r(tree, Compatibility::AsrRos);
    const auto& demo = d.demos.at(cat);
    for (std::size_t t = 0; t < demo.snapshots.size(); t += 25) {
      INFO(cat << " snapshot " << t);
      CHECK(best_of(r, demo.snapshots[t], Rater::Simple) == Approx(1.0).margin(1e-6));
    }
  }
}

TEST_CASE("story_1: learned trees recognize full snapshots with 1.0", "[real][story_1]") {
  const auto& d = load("recordings/story_1.sqlite");
  for (const auto& [cat, demo] : d.demos) {
    const IsmTree tree = learn_tree(demo, {});
    // Every object of the category is a leaf somewhere; sub-ISMs are named _sub<k>.
    std::set<MemberKey> objects;
    for (const auto& s : demo.snapshots) {
      for (const auto& o : s) objects.insert({o.type, o.instance_id});
    }
    std::set<MemberKey> leaves;
    for (const auto& [k, n] : tree.leaf_occurrences()) leaves.insert(k);
    CHECK(leaves == objects);
    for (const auto& [name, m] : tree.isms)
      CHECK((name == cat || name.rfind(cat + "_sub", 0) == 0));
    const Recognizer r(tree);
    for (std::size_t t = 0; t < demo.snapshots.size(); t += 25) {
      INFO(cat << " snapshot " << t);
      CHECK(best_of(r, demo.snapshots[t], Rater::Simple) == Approx(1.0).margin(1e-6));
      CHECK(best_of(r, demo.snapshots[t], Rater::Apo) == Approx(1.0).margin(1e-6));
    }
  }
}

TEST_CASE("story_1: dropping the Cup from the first Gedeck_Schrank_2 snapshot",
          "[real][story_1][reference]") {
  // Reference values measured with the original asr-ros library (simple rater, 0.1 m, 30°).
  const auto& d = load("recordings/story_1.sqlite");
  const auto input = without(d.demos.at("Gedeck_Schrank_2").snapshots.at(0), "Cup");
  const Recognizer schrank(d.imported.at("Gedeck_Schrank_2"), Compatibility::AsrRos);
  const Recognizer ende(d.imported.at("Gedeck_Ende"), Compatibility::AsrRos);
  CHECK(best_of(schrank, input, Rater::Simple) == Approx(0.875).margin(1e-9));  // 14 of 16
  CHECK(best_of(ende, input, Rater::Simple) == Approx(0.75).margin(1e-9));
}

TEST_CASE("story_1: confidences are invariant under rigid transforms",
          "[real][story_1][property]") {
  const auto& d = load("recordings/story_1.sqlite");
  std::mt19937_64 rng(2024);
  const auto& demo = d.demos.at("Gedeck_Schrank_2");
  std::vector<std::pair<std::string, Recognizer>> recognizers;
  for (const auto& [cat, tree] : d.imported)
    recognizers.emplace_back(cat, Recognizer(tree, Compatibility::AsrRos));
  for (int trial = 0; trial < 6; ++trial) {
    auto input = demo.snapshots.at(static_cast<std::size_t>(trial) * 17);
    if (trial % 2) input = without(input, "marker_3");
    const auto T = random_transform(rng);
    auto moved = input;
    for (auto& o : moved) o.pose = T.compose(o.pose);
    for (const auto& [cat, r] : recognizers) {
      INFO(cat << " trial " << trial);
      CHECK(best_of(r, moved, Rater::Simple) ==
            Approx(best_of(r, input, Rater::Simple)).margin(1e-9));
    }
  }
}

TEST_CASE("legacy levels.sqlite: the 17-level chain recognizes its snapshots", "[real][levels]") {
  const auto& d = load("recordings/legacy/levels.sqlite");
  const auto& tree = d.imported.at("pattern0");
  CHECK(tree.height() == 16);
  const Recognizer r(tree, Compatibility::AsrRos);
  const auto& demo = d.demos.at("pattern0");
  for (std::size_t t : {0u, 199u, 399u}) {
    CHECK(best_of(r, demo.snapshots[t], Rater::Simple) == Approx(1.0).margin(1e-6));
  }
}

TEST_CASE("legacy experiment_2 and smacks_throne recognize their snapshots", "[real][legacy]") {
  for (const std::string file :
       {"recordings/legacy/experiment_2.sqlite", "recordings/legacy/smacks_throne.sqlite"}) {
    const auto& d = load(file);
    for (const auto& [cat, tree] : d.imported) {
      const Recognizer imported(tree, Compatibility::AsrRos);
      const Recognizer learned(learn_tree(d.demos.at(cat), {}));
      const auto leaves = learned.tree().leaf_occurrences();
      const double E = learned.tree().root_ism().expected_max_weight;
      const auto& demo = d.demos.at(cat);
      for (std::size_t t = 0; t < demo.snapshots.size(); t += 10) {
        INFO(file << " " << cat << " " << t);
        // The asr-ros E is a mean over snapshots, so the original caps at 1.0.
        CHECK(best_of(imported, demo.snapshots[t], Rater::Simple) == Approx(1.0).margin(1e-6));
        // Ours is the number of leaf occurrences: a snapshot lacking some object of the
        // category scores the share of the objects it has.
        double present = 0.0;
        for (const auto& o : demo.snapshots[t])
          present += leaves.at(MemberKey{o.type, o.instance_id});
        CHECK(best_of(learned, demo.snapshots[t], Rater::Simple) ==
              Approx(present / E).margin(1e-6));
        CHECK(best_of(learned, demo.snapshots[t], Rater::Apo) == Approx(present / E).margin(1e-6));
      }
    }
  }
}

TEST_CASE("the accumulator with its bounds gives what brute force gives",
          "[real][property][exhaustive]") {
  // Every voted pose against every other, no neighbourhood, no bounds: the same instances.
  const auto& b = load("recordings/breakfast_merge.sqlite");
  const auto& s1 = load("recordings/story_1.sqlite");
  std::vector<std::pair<Recognizer, scene::Snapshot>> cases;
  for (const auto& [cat, tree] : b.imported) {
    const auto& snap = b.demos.at(cat).snapshots.at(3);
    cases.emplace_back(Recognizer(tree, Compatibility::AsrRos), without(snap, snap.front().type));
    cases.emplace_back(Recognizer(learn_tree(b.demos.at(cat), {})),
                       without(snap, snap.back().type));
  }
  {
    const auto& snap = s1.demos.at("Gedeck_Schrank_2").snapshots.at(5);
    cases.emplace_back(Recognizer(s1.imported.at("Gedeck_Schrank_2"), Compatibility::AsrRos),
                       without(snap, "Cup"));
    cases.emplace_back(Recognizer(learn_tree(s1.demos.at("Spuelkorb_3"), {})), snap);
  }
  for (auto& [r, input] : cases) {
    for (auto rater : {Rater::Simple, Rater::Apo}) {
      RecognitionParameters fast;
      fast.rater = rater;
      RecognitionParameters brute = fast;
      brute.exhaustive = true;
      ism::RecognitionStats fs, bs;
      const auto a = r.recognize(input, fast, &fs);
      const auto e = r.recognize(input, brute, &bs);
      INFO(r.tree().root << (rater == Rater::Simple ? " simple" : " apo"));
      REQUIRE(a.size() == e.size());
      for (std::size_t i = 0; i < a.size(); ++i) {
        CHECK(a[i].confidence == Approx(e[i].confidence).margin(1e-12));
        CHECK(a[i].reference_pose.is_approx(e[i].reference_pose, 1e-12, 1e-9));
        CHECK(a[i].objects.size() == e[i].objects.size());
      }
      CHECK(fs.support_tests <= bs.support_tests);
    }
  }
}

namespace {
// Everything an instance says, for exact comparison.
void check_same_instances(const std::vector<SceneInstance>& a,
                          const std::vector<SceneInstance>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].id == b[i].id);
    CHECK(a[i].confidence == b[i].confidence);
    CHECK(a[i].weight == b[i].weight);
    CHECK(a[i].complete == b[i].complete);
    CHECK(a[i].missing == b[i].missing);
    REQUIRE(a[i].objects.size() == b[i].objects.size());
    for (std::size_t k = 0; k < a[i].objects.size(); ++k) {
      CHECK(a[i].objects[k].input_index == b[i].objects[k].input_index);
      CHECK(a[i].objects[k].score == b[i].objects[k].score);
    }
  }
}
}  // namespace

TEST_CASE("story_1: supporters that score the same are chosen as brute force chooses them",
          "[real][property][exhaustive]") {
  // Under the Simple rater every supporter of a key scores its weight, so ties are common; the
  // assignment takes the lowest source index among them, and the bounded search must not skip
  // one for an equally scored supporter it found first (a search that did matched other objects
  // than brute force in some of these partial snapshots: 13 failed checks).
  const auto& s1 = load("recordings/story_1.sqlite");
  std::size_t compared = 0;
  for (const auto& [cat, tree] : s1.imported) {
    const Recognizer r(tree, Compatibility::AsrRos);
    std::mt19937_64 rng(1);
    auto objects = s1.demos.at(cat).snapshots.at(1);
    std::shuffle(objects.begin(), objects.end(), rng);
    RecognitionParameters fast;
    fast.rater = Rater::Simple;
    RecognitionParameters brute = fast;
    brute.exhaustive = true;
    std::vector<scene::ObjectObservation> found;
    for (std::size_t k = 0; k < objects.size(); ++k) {
      found.push_back(objects[k]);
      if (k + 1 < objects.size() && k % 2 == 0) continue;
      INFO(cat << " with " << found.size() << " objects");
      check_same_instances(r.recognize(found, fast), r.recognize(found, brute));
      ++compared;
    }
  }
  CHECK(compared > 8);
}

TEST_CASE("incremental recognition with a cache gives what recognition from scratch gives",
          "[real][property][incremental]") {
  // Objects arrive a few at a time in a seeded random order, as in a session; every call with
  // the cache answers exactly as a call without it, and the cache is used.
  const auto& s1 = load("recordings/story_1.sqlite");
  for (const auto& [cat, tree] : s1.imported) {
    const Recognizer r(tree, Compatibility::AsrRos);
    for (std::uint64_t seed : {1u, 2u}) {
      std::mt19937_64 rng(seed);
      auto objects = s1.demos.at(cat).snapshots.at(seed);
      std::shuffle(objects.begin(), objects.end(), rng);
      // A stray object of another category's type arrives too (it must not disturb the cache).
      for (const auto& [other, demo] : s1.demos) {
        if (other != cat) objects.insert(objects.begin() + 1, demo.snapshots.front().front());
        break;
      }
      RecognitionCache cache;
      RecognitionParameters p;
      p.rater = seed == 1 ? Rater::Simple : Rater::Apo;
      std::vector<scene::ObjectObservation> found;
      for (std::size_t k = 0; k < objects.size(); ++k) {
        found.push_back(objects[k]);
        if (k + 1 < objects.size() && k % 2 == 0) continue;  // two new objects per call
        INFO(cat << " seed " << seed << " with " << found.size() << " objects");
        const auto fresh = r.recognize(found, p);
        const auto again = r.recognize(found, p, nullptr, &cache);
        check_same_instances(again, fresh);
      }
      CHECK(cache.evaluated() > 0);
      CHECK(cache.reused() > 0);
      // The same objects once more: every ISM is taken over.
      const std::size_t before = cache.evaluated();
      check_same_instances(r.recognize(found, p, nullptr, &cache), r.recognize(found, p));
      CHECK(cache.evaluated() == before);
      // Other parameters do not reuse what was found under the old ones.
      RecognitionParameters q = p;
      q.bin_size_m = 0.2;
      check_same_instances(r.recognize(found, q, nullptr, &cache), r.recognize(found, q));
      CHECK(cache.evaluated() > before);
    }
  }
}

TEST_CASE("an acceptance threshold gives the instances above it that no threshold gives",
          "[real][property][bounds]") {
  // With min_confidence, the root ISM skips the bins and origins whose bound cannot reach it
  // (less 1e-9); the instances it answers are exactly those of a recognition without the
  // threshold that reach it, also through a cache used with several thresholds in turn.
  const auto& d = load("recordings/story_1.sqlite");
  std::size_t compared = 0, dropped = 0;
  for (const auto& [cat, tree] : d.imported) {
    const Recognizer r(tree, Compatibility::AsrRos);
    RecognitionCache cache;
    for (const auto& [demo_cat, demo] : d.demos) {
      for (std::size_t k : {0u, 5u}) {
        if (k >= demo.snapshots.size()) continue;
        const auto& snap = demo.snapshots[k];
        for (const auto& objects : {without(snap, snap.front().type), snap}) {
          RecognitionParameters all;
          all.rater = Rater::Simple;
          const auto every = r.recognize(objects, all);
          for (double m : {1.0, 0.9, 0.75, 0.5, 0.3}) {
            INFO(cat << " against " << demo_cat << " snapshot " << k << " min_confidence " << m);
            std::vector<SceneInstance> expected;
            for (const auto& inst : every)
              if (inst.confidence >= m) expected.push_back(inst);
            RecognitionParameters p = all;
            p.min_confidence = m;
            RecognitionStats bounded, unbounded;
            check_same_instances(r.recognize(objects, p, &bounded), expected);
            check_same_instances(r.recognize(objects, p, nullptr, &cache), expected);
            r.recognize(objects, all, &unbounded);
            CHECK(bounded.support_tests <= unbounded.support_tests);
            dropped += every.size() - expected.size();
            ++compared;
          }
          check_same_instances(r.recognize(objects, all, nullptr, &cache), every);
        }
      }
    }
  }
  CHECK(compared > 100);
  CHECK(dropped > 0);
}

TEST_CASE("recognition on an executor gives what inline recognition gives",
          "[real][property][executor]") {
  // The ISMs of one height run side by side, and so do slices of the bins of an ISM whose search
  // is heavy (the full story_1 snapshots' root ISMs); instances, scores and matched inputs are
  // the same.
  ThreadPool pool(3);
  for (const char* file : {"recordings/story_1.sqlite", "recordings/legacy/experiment_2.sqlite"}) {
    const auto& data = load(file);
    for (const auto& [cat, tree] : data.imported) {
      const Recognizer r(tree, Compatibility::AsrRos);
      for (std::size_t k : {0u, 3u}) {
        const auto& snap = data.demos.at(cat).snapshots.at(k);
        RecognitionParameters inline_params;
        RecognitionParameters parallel = inline_params;
        parallel.executor = &pool;
        INFO(file << " " << cat << " snapshot " << k);
        for (const auto& objects : {without(snap, snap.front().type), snap}) {
          RecognitionStats a, b;
          check_same_instances(r.recognize(objects, parallel, &b),
                               r.recognize(objects, inline_params, &a));
          CHECK(a.support_tests == b.support_tests);
          CHECK(a.origins_evaluated == b.origins_evaluated);
        }
      }
    }
  }
}

TEST_CASE("several categories side by side give what recognizing each in turn gives",
          "[real][property][executor]") {
  // recognize_all runs each category's recognition as a task of the executor, the heaviest
  // first: the instances (joined in the given category order, then stably by confidence) and the
  // summed statistics equal those of recognizing the categories one after the other, inline. The
  // categories are given in reverse name order, so the heaviest (Gedeck_Ende) is handed out first
  // but joined last.
  const auto& d = load("recordings/story_1.sqlite");
  std::vector<Recognizer> recognizers;
  for (auto it = d.imported.rbegin(); it != d.imported.rend(); ++it)
    recognizers.emplace_back(it->second, Compatibility::AsrRos);
  std::vector<const Recognizer*> all;
  for (const auto& r : recognizers) all.push_back(&r);
  ThreadPool pool(3);
  for (const auto& [cat, demo] : d.demos) {
    const auto& snap = demo.snapshots.at(0);
    INFO(cat);
    for (const auto& objects : {without(snap, snap.front().type), snap}) {
      RecognitionParameters one;
      RecognitionStats in_turn;
      std::vector<SceneInstance> expected;
      for (const auto& r : recognizers) {
        auto found = r.recognize(objects, one, &in_turn);
        expected.insert(expected.end(), found.begin(), found.end());
      }
      std::stable_sort(expected.begin(), expected.end(),
                       [](const SceneInstance& a, const SceneInstance& b) {
                         return a.confidence > b.confidence;
                       });
      RecognitionParameters side_by_side;
      side_by_side.executor = &pool;
      RecognitionStats together;
      const auto got = recognize_all(all, objects, side_by_side, &together);
      REQUIRE(!got.empty());
      check_same_instances(got, expected);
      for (std::size_t i = 0; i < got.size(); ++i) CHECK(got[i].category == expected[i].category);
      CHECK(together.votes_cast == in_turn.votes_cast);
      CHECK(together.support_tests == in_turn.support_tests);
      CHECK(together.results == in_turn.results);
      CHECK(together.most_ism_results == in_turn.most_ism_results);
    }
  }
}

TEST_CASE("story_1: a cross-category confidence that hinges on a tie among a sub-ISM's origins",
          "[real][story_1][reference]") {
  // gedeck's snapshot 8 rated against Gedeck_Schrank_2 (issue 28: ours 0.3125, asr-ros 0.25).
  // A sub-ISM's bin holds origins of equal confidence at different reference poses; the bin's
  // result is one of them, and the root rates the two differently. Either value is a result of
  // the model; which one is reported depends only on the tie-break (ours: the first in origin
  // order, a documented order that input order cannot change; asr-ros: the order of an unstable
  // sort by weight, i.e. of the input). ALGORITHMS.md §3.3.
  const auto& d = load("recordings/story_1.sqlite");
  const Recognizer schrank(d.imported.at("Gedeck_Schrank_2"), Compatibility::AsrRos);
  const auto& gedeck = d.demos.at("gedeck").snapshots;
  const auto rated = [&](const scene::Snapshot& s, TieBreak tie, bool exhaustive) {
    RecognitionParameters p;
    p.rater = Rater::Simple;
    p.tie_break = tie;
    p.exhaustive = exhaustive;
    const auto res = schrank.recognize(s, p);
    return res.empty() ? 0.0 : res.front().confidence;
  };
  CHECK(rated(gedeck.at(8), TieBreak::First, false) == Approx(5.0 / 16).margin(1e-9));
  CHECK(rated(gedeck.at(8), TieBreak::Last, false) == Approx(4.0 / 16).margin(1e-9));
  // The bounded search breaks ties as brute force does, either way.
  CHECK(rated(gedeck.at(8), TieBreak::Last, true) == Approx(4.0 / 16).margin(1e-9));
  CHECK(rated(gedeck.at(8), TieBreak::First, true) == Approx(5.0 / 16).margin(1e-9));
  // Ours does not depend on the order the objects come in.
  scene::Snapshot shuffled = gedeck.at(8);
  std::mt19937_64 rng(8);
  for (int i = 0; i < 5; ++i) {
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    CHECK(rated(shuffled, TieBreak::First, false) == Approx(5.0 / 16).margin(1e-9));
  }
  // Not every snapshot has such a tie: most rate the same under both tie-breaks.
  int hinging = 0;
  for (std::size_t t = 0; t < gedeck.size(); t += 4)
    hinging += rated(gedeck[t], TieBreak::First, false) != rated(gedeck[t], TieBreak::Last, false);
  CHECK(hinging >= 1);
  CHECK(hinging <= 3);
}
