#pragma once
// The search for a cheap relation topology (ALGORITHMS.md §2.5): neighbours that add, remove or
// swap one relation (connected ones only, at most a sample of them), and three searches over
// them — record hunt (the default), hill climbing and simulated annealing — from a random
// topology, the best star or a given one. Deterministic for a seed; costs are memoised.
#include <cstdint>
#include <functional>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "engine/common/enum_names.hpp"
#include "engine/common/random.hpp"
#include "engine/topology/cost.hpp"

namespace asr::topology {

enum class Search { RecordHunt, HillClimbing, Annealing };
enum class Start { Random, BestStar, Given };
inline constexpr EnumNames<Search, 3> kSearchNames{{{{Search::RecordHunt, "record_hunt"},
                                                     {Search::HillClimbing, "hill_climbing"},
                                                     {Search::Annealing, "annealing"}}}};
inline constexpr EnumNames<Start, 3> kStartNames{
    {{{Start::Random, "random"}, {Start::BestStar, "best_star"}, {Start::Given, "given"}}}};

struct SearchParameters {
  Search search = Search::RecordHunt;
  Start start = Start::Random;
  std::optional<Topology> given;  // Start::Given
  int max_neighbours = 20;        // sampled per step
  int restarts = 0;               // hill climbing: further runs from random topologies
  double record_delta = 0.02;     // record hunt: δ₀
  double temperature = 1.0;       // annealing: T₀, ×cooling every `cooling_every` neighbours
  double cooling = 0.85;
  int cooling_every = 8;
  double min_temperature = 0.005;
  int max_evaluations = 2000;  // a bound on the topologies evaluated
  std::uint64_t seed = 1;
};

struct Progress {
  std::size_t evaluated = 0;  // topologies evaluated (memoised ones once)
  double best_cost = 0.0;
  double current_cost = 0.0;
  int steps = 0;  // moves taken
};

struct SearchResult {
  Topology best;
  CostTerms terms;
  std::size_t evaluated = 0;
  int steps = 0;
};

// The connected neighbours of `t` that change one relation among the relatable pairs, in a
// seeded random order, at most `limit`.
std::vector<Topology> neighbours(const Topology& t, const std::vector<std::vector<char>>& relatable,
                                 int limit, Rng& rng);

// A random connected topology over the relatable pairs: a random spanning tree plus each other
// relatable pair with probability 1/4. nullopt if the pairs do not connect the objects.
std::optional<Topology> random_topology(const std::vector<std::vector<char>>& relatable, Rng& rng);

// Runs the search on the model. `on_progress` (optional) is told after every step; `stop`
// ends the search with Cancelled.
SearchResult search(CostModel& model, const SearchParameters& params,
                    const std::function<void(const Progress&)>& on_progress = {},
                    std::stop_token stop = {});

std::string_view search_name(Search s);
std::optional<Search> search_from(const std::string& name);
std::string_view start_name(Start s);
std::optional<Start> start_from(const std::string& name);

}  // namespace asr::topology
