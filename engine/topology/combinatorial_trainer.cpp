#include "engine/topology/combinatorial_trainer.hpp"

#include <cmath>

#include "engine/common/check.hpp"
#include "engine/common/error.hpp"
#include "engine/ism/tracks.hpp"

namespace asr::topology {

void CombinatorialParameters::validate() const {
  tracks.validate();
  cost.recognition.validate();
  ASR_REQUIRE(cost.test_sets >= 10 && cost.test_sets <= 10000, "/test_sets", "must be in 10…10000");
  ASR_REQUIRE(std::isfinite(cost.accept) && cost.accept > 0.0 && cost.accept <= 1.0, "/accept",
              "must be in (0, 1]");
  for (const auto& [w, name] : {std::pair{cost.alpha, "/alpha"}, std::pair{cost.beta, "/beta"},
                                std::pair{cost.gamma, "/gamma"}})
    ASR_REQUIRE(std::isfinite(w) && w >= 0.0 && w <= 1000.0, name, "must be in [0, 1000]");
  ASR_REQUIRE(cost.held_out >= 0 && cost.held_out <= 1000, "/held_out", "must be in 0…1000");
  ASR_REQUIRE(cost.evaluation_snapshots >= 4 && cost.evaluation_snapshots <= 1000,
              "/evaluation_snapshots", "must be in 4…1000");
  ASR_REQUIRE(cost.predictions >= 1 && cost.predictions <= 100, "/predictions", "must be in 1…100");
  ASR_REQUIRE(cost.max_levels >= 1 && cost.max_levels <= 10, "/max_levels", "must be in 1…10");
  ASR_REQUIRE(search.max_neighbours >= 1 && search.max_neighbours <= 1000, "/max_neighbours",
              "must be in 1…1000");
  ASR_REQUIRE(search.restarts >= 0 && search.restarts <= 100, "/restarts", "must be in 0…100");
  ASR_REQUIRE(std::isfinite(search.record_delta) && search.record_delta >= 0.0 &&
                  search.record_delta <= 1.0,
              "/record_delta", "must be in [0, 1]");
  ASR_REQUIRE(
      std::isfinite(search.temperature) && search.temperature > 0.0 && search.temperature <= 1000.0,
      "/temperature", "must be in (0, 1000]");
  ASR_REQUIRE(std::isfinite(search.cooling) && search.cooling > 0.0 && search.cooling < 1.0,
              "/cooling", "must be in (0, 1)");
  ASR_REQUIRE(search.cooling_every >= 1 && search.cooling_every <= 1000, "/cooling_every",
              "must be in 1…1000");
  ASR_REQUIRE(std::isfinite(search.min_temperature) && search.min_temperature > 0.0 &&
                  search.min_temperature < search.temperature,
              "/min_temperature", "must be in (0, temperature)");
  ASR_REQUIRE(search.max_evaluations >= 1 && search.max_evaluations <= 100000, "/max_evaluations",
              "must be in 1…100000");
  ASR_REQUIRE(search.start != Start::Given || search.given.has_value(), "/start_topology",
              "is required for start 'given'");
}

CombinatorialResult learn_tree_combinatorial(
    const scene::Demonstration& demo, const CombinatorialParameters& params,
    const std::function<void(const Progress&)>& on_progress) {
  params.validate();
  scene::validate_category_name(demo.category, "/category");
  CombinatorialResult out;
  std::vector<ism::Track> tracks = ism::build_tracks(demo, params.tracks.skips);
  if (tracks.empty())
    throw Conflict("scene category '" + demo.category +
                   "' has no demonstrated objects to learn from");
  ism::analyse_tracks(tracks, params.tracks, &out.report);
  const std::size_t L = tracks.front().poses.size();
  std::vector<int> snapshot_index(L);
  for (std::size_t i = 0; i < L; ++i)
    snapshot_index[i] = static_cast<int>(i * (static_cast<std::size_t>(params.tracks.skips) + 1));
  if (params.search.given && params.search.given->size() != static_cast<int>(tracks.size()))
    throw InvalidArgument("/start_topology", "must relate the " + std::to_string(tracks.size()) +
                                                 " objects of the demonstration");
  // The evaluations on evenly spaced snapshots; the result learns from all of them.
  std::vector<std::size_t> sample;
  const std::size_t keep =
      std::min<std::size_t>(L, static_cast<std::size_t>(params.cost.evaluation_snapshots));
  for (std::size_t k = 0; k < keep; ++k) sample.push_back(k * L / keep);
  std::vector<ism::Track> eval_tracks = tracks;
  std::vector<int> eval_index;
  for (auto& t : eval_tracks) {
    t.poses.clear();
    for (std::size_t s : sample)
      t.poses.push_back(tracks[static_cast<std::size_t>(&t - eval_tracks.data())].poses[s]);
  }
  for (std::size_t s : sample) eval_index.push_back(snapshot_index[s]);
  CostModel model(eval_tracks, eval_index, demo.category, params.cost, params.executor,
                  params.stop);
  Rng probe(1);
  if (!random_topology(model.relatable(), probe))
    throw InvalidArgument("/",
                          "the demonstrated objects never appear together: no relation "
                          "topology connects them");
  const SearchResult found = search(model, params.search, on_progress, params.stop);
  auto built =
      tree_from_topology(tracks, snapshot_index, found.best, demo.category, params.cost.max_levels);
  if (!built) throw InvalidArgument("/", "no relation topology of this demonstration makes a tree");
  out.tree = std::move(built->tree);
  out.levels = built->levels;
  out.topology = found.best;
  out.terms = found.terms;
  out.bounds = model.bounds();
  out.evaluated = found.evaluated;
  out.steps = found.steps;
  for (const auto& [a, b] : found.best.relations())
    out.relations.emplace_back(tracks[static_cast<std::size_t>(a)].key,
                               tracks[static_cast<std::size_t>(b)].key);
  return out;
}

}  // namespace asr::topology
