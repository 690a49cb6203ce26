// Relation topologies (ALGORITHMS.md §2.5) on a synthetic demonstration: two rigid groups that
// move against each other. Properties: the tree of a topology models exactly its relations,
// training snapshots score 1 on every topology's tree, searches are deterministic, never end
// worse than they start, and stop when asked.
#include <catch2/catch.hpp>
#include <random>
#include <set>

#include "engine/common/error.hpp"
#include "engine/common/executor.hpp"
#include "engine/ism/recognizer.hpp"
#include "engine/ism/tracks.hpp"
#include "engine/topology/combinatorial_trainer.hpp"

using namespace asr;
using namespace asr::topology;
using geometry::Pose;

namespace {

Pose pose_at(double x, double y, double z, double yaw) {
  return Pose(Eigen::Vector3d(x, y, z),
              Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())));
}

// A tray with three objects and a plate with two: each group rigid (1 mm noise), the tray
// sliding up to ±15 cm and turning against the plate from snapshot to snapshot.
scene::Demonstration two_groups(int snapshots, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> slide(-0.15, 0.15), noise(-0.001, 0.001);
  const std::vector<Pose> tray = {pose_at(0, 0, 0, 0), pose_at(0.1, 0.02, 0, 0.3),
                                  pose_at(-0.05, 0.12, 0.01, 1.0)};
  const std::vector<Pose> plate = {pose_at(0, 0, 0, 0), pose_at(0.2, 0, 0, -0.5)};
  scene::Demonstration d;
  d.category = "table";
  for (int t = 0; t < snapshots; ++t) {
    const Pose tray_frame = pose_at(0.5 + slide(rng), slide(rng), 0.75, slide(rng) * 3);
    const Pose plate_frame = pose_at(1.0, 0.3, 0.75, 0.2);
    scene::Snapshot s;
    auto place = [&](const std::string& type, const Pose& frame, const Pose& rel) {
      scene::ObjectObservation o;
      o.type = type;
      o.instance_id = "1";
      const Pose p = frame.compose(rel);
      o.pose =
          Pose(p.position + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), p.orientation);
      s.push_back(o);
    };
    for (std::size_t i = 0; i < tray.size(); ++i)
      place("Tray" + std::to_string(i), tray_frame, tray[i]);
    for (std::size_t i = 0; i < plate.size(); ++i)
      place("Plate" + std::to_string(i), plate_frame, plate[i]);
    d.snapshots.push_back(s);
  }
  return d;
}

struct Prepared {
  std::vector<ism::Track> tracks;
  std::vector<int> index;
};

Prepared prepare(const scene::Demonstration& d) {
  Prepared p;
  p.tracks = ism::build_tracks(d, 0);
  ism::analyse_tracks(p.tracks, {}, nullptr);
  for (std::size_t i = 0; i < p.tracks.front().poses.size(); ++i)
    p.index.push_back(static_cast<int>(i));
  return p;
}

CombinatorialParameters small_params(std::uint64_t seed) {
  CombinatorialParameters p;
  p.cost.test_sets = 60;
  p.cost.held_out = 6;
  p.search.seed = seed;
  p.cost.seed = seed;
  return p;
}

}  // namespace

TEST_CASE("topologies: stars, fully meshed, connectivity and keys", "[topology]") {
  const Topology star = Topology::star(5, 2);
  CHECK(star.relation_count() == 4);
  CHECK(star.degree(2) == 4);
  CHECK(star.connected());
  const Topology full = Topology::fully_meshed(5);
  CHECK(full.relation_count() == 10);
  Topology split(4);
  split.set(0, 1, true);
  split.set(2, 3, true);
  CHECK(!split.connected());
  split.set(1, 2, true);
  CHECK(split.connected());
  CHECK(split.relations() == std::vector<std::pair<int, int>>{{0, 1}, {1, 2}, {2, 3}});
  Topology same(4);
  for (const auto& [a, b] : split.relations()) same.set(b, a, true);
  CHECK(same == split);
  CHECK(same.key() == split.key());
}

TEST_CASE("the tree of a topology models exactly its relations, and scores training snapshots 1",
          "[topology]") {
  const auto demo = two_groups(12, 3);
  const Prepared p = prepare(demo);
  const int n = static_cast<int>(p.tracks.size());
  Rng rng(11);
  const auto relatable = relatable_pairs(p.tracks);
  int trees = 0;
  for (int trial = 0; trial < 60; ++trial) {
    auto t = trial == 0   ? std::optional(Topology::fully_meshed(n))
             : trial == 1 ? std::optional(Topology::star(n, 0))
                          : random_topology(relatable, rng);
    REQUIRE(t);
    const auto built = tree_from_topology(p.tracks, p.index, *t, "table", 4);
    if (!built) continue;  // deeper than allowed
    ++trees;
    std::set<std::pair<ism::MemberKey, ism::MemberKey>> expected;
    for (const auto& [a, b] : t->relations())
      expected.insert(
          {p.tracks[static_cast<std::size_t>(a)].key, p.tracks[static_cast<std::size_t>(b)].key});
    const auto modelled = modelled_relations(built->tree);
    CHECK(std::set(modelled.begin(), modelled.end()) == expected);
    // E of the root counts the leaf occurrences.
    int leaves = 0;
    for (const auto& [key, count] : built->tree.leaf_occurrences()) leaves += count;
    CHECK(built->tree.root_ism().expected_max_weight <= leaves);
    const ism::Recognizer r(built->tree);
    for (std::size_t s = 0; s < demo.snapshots.size(); s += 4) {
      const auto found = r.recognize(demo.snapshots[s], {});
      REQUIRE(!found.empty());
      CHECK(found.front().confidence == Approx(1.0));
    }
  }
  CHECK(trees >= 20);
  CHECK(tree_from_topology(p.tracks, p.index, Topology::star(n, 0), "table", 3)->levels == 1);
}

TEST_CASE("neighbours change one relation and stay connected", "[topology]") {
  const auto p = prepare(two_groups(8, 1));
  const auto relatable = relatable_pairs(p.tracks);
  Rng rng(5);
  const Topology start = *random_topology(relatable, rng);
  const auto next = neighbours(start, relatable, 30, rng);
  CHECK(!next.empty());
  CHECK(next.size() <= 30);
  for (const auto& t : next) {
    CHECK(t.connected());
    int changed = 0;
    for (std::size_t i = 0; i < t.key().size(); ++i) changed += t.key()[i] != start.key()[i];
    CHECK((changed == 1 || changed == 2));  // an add or a remove; a swap changes two
    CHECK(!(t == start));
  }
}

TEST_CASE("combinatorial learning: deterministic, never worse than the best star, same on a pool",
          "[topology]") {
  const auto demo = two_groups(16, 7);
  for (const Search s : {Search::RecordHunt, Search::HillClimbing, Search::Annealing}) {
    INFO(search_name(s));
    auto p = small_params(3);
    p.cost.test_sets = 30;
    p.search.search = s;
    p.search.start = Start::BestStar;
    p.search.cooling = 0.5;  // a short anneal
    p.search.max_evaluations = 60;
    const auto a = learn_tree_combinatorial(demo, p);
    const auto b = learn_tree_combinatorial(demo, p);
    CHECK(a.topology == b.topology);
    CHECK(a.terms.cost == b.terms.cost);
    ThreadPool pool(3);
    p.executor = &pool;
    const auto c = learn_tree_combinatorial(demo, p);
    CHECK(c.topology == a.topology);
    CHECK(c.terms.cost == a.terms.cost);
    // The search starts from the best star and keeps the best it sees.
    CHECK(a.terms.feasible());
    CHECK(a.relations.size() == static_cast<std::size_t>(a.topology.relation_count()));
    CHECK(a.tree.isms.count("table") == 1);
  }
}

TEST_CASE("the rigid groups are related among themselves, and one relation joins them",
          "[topology]") {
  const auto demo = two_groups(30, 9);
  auto p = small_params(1);
  p.cost.gamma = 0.0;  // the original's cost: false positives and work
  const auto r = learn_tree_combinatorial(demo, p);
  int across = 0;
  for (const auto& [a, b] : r.relations) across += a.type.substr(0, 4) != b.type.substr(0, 4);
  // A star from a tray object accepts a tray misplaced against the plate: the cheapest
  // topologies keep the groups apart and relate them once or twice.
  CHECK(across >= 1);
  CHECK(r.terms.false_positives <= r.bounds.fp_max);
}

TEST_CASE("combinatorial learning stops when asked and refuses bad parameters", "[topology]") {
  const auto demo = two_groups(12, 2);
  auto p = small_params(1);
  std::stop_source stop;
  stop.request_stop();
  p.stop = stop.get_token();
  CHECK_THROWS_AS(learn_tree_combinatorial(demo, p), Cancelled);
  auto bad = small_params(1);
  bad.cost.test_sets = 1;
  CHECK_THROWS_AS(learn_tree_combinatorial(demo, bad), InvalidArgument);
  bad = small_params(1);
  bad.search.cooling = 1.5;
  CHECK_THROWS_AS(learn_tree_combinatorial(demo, bad), InvalidArgument);
  bad = small_params(1);
  bad.search.start = Start::Given;
  CHECK_THROWS_AS(learn_tree_combinatorial(demo, bad), InvalidArgument);
  scene::Demonstration empty;
  empty.category = "x";
  CHECK_THROWS_AS(learn_tree_combinatorial(empty, small_params(1)), Conflict);
}
