#include "engine/topology/search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/common/error.hpp"

namespace asr::topology {

namespace {

// One relation changed: added (a, b), removed (c, d), or both (a swap).
struct Move {
  int a = -1, b = -1;  // added
  int c = -1, d = -1;  // removed
};

template <class T>
void shuffle(std::vector<T>& v, Rng& rng) {
  for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.uniform_index(i)]);
}

}  // namespace

std::vector<Topology> neighbours(const Topology& t, const std::vector<std::vector<char>>& relatable,
                                 int limit, Rng& rng) {
  const int n = t.size();
  std::vector<std::pair<int, int>> present, absent;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (t.has(a, b))
        present.emplace_back(a, b);
      else if (relatable[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)])
        absent.emplace_back(a, b);
    }
  }
  std::vector<Move> moves;
  for (const auto& [a, b] : absent) moves.push_back({a, b, -1, -1});
  for (const auto& [c, d] : present) moves.push_back({-1, -1, c, d});
  for (const auto& [c, d] : present) {
    for (const auto& [a, b] : absent) moves.push_back({a, b, c, d});
  }
  shuffle(moves, rng);
  std::vector<Topology> out;
  for (const Move& m : moves) {
    if (static_cast<int>(out.size()) >= limit) break;
    Topology next = t;
    if (m.a >= 0) next.set(m.a, m.b, true);
    if (m.c >= 0) next.set(m.c, m.d, false);
    if (next.connected()) out.push_back(std::move(next));
  }
  return out;
}

std::optional<Topology> random_topology(const std::vector<std::vector<char>>& relatable, Rng& rng) {
  const int n = static_cast<int>(relatable.size());
  Topology t(n);
  if (n <= 1) return t;
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  shuffle(order, rng);
  std::vector<int> in_tree = {order.front()};
  std::vector<int> waiting(order.begin() + 1, order.end());
  // Each waiting object joins a random object of the tree it is relatable with.
  for (bool progress = true; !waiting.empty() && progress;) {
    progress = false;
    for (auto it = waiting.begin(); it != waiting.end();) {
      std::vector<int> partners;
      for (int p : in_tree) {
        if (relatable[static_cast<std::size_t>(*it)][static_cast<std::size_t>(p)])
          partners.push_back(p);
      }
      if (partners.empty()) {
        ++it;
        continue;
      }
      t.set(*it, partners[rng.uniform_index(partners.size())], true);
      in_tree.push_back(*it);
      it = waiting.erase(it);
      progress = true;
    }
  }
  if (!waiting.empty()) return std::nullopt;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!t.has(a, b) && relatable[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] &&
          rng.uniform_index(4) == 0)
        t.set(a, b, true);
    }
  }
  return t;
}

namespace {

// The state every search shares: the model, the best found, progress.
class Walk {
 public:
  Walk(CostModel& model, const SearchParameters& p,
       const std::function<void(const Progress&)>& on_progress, std::stop_token stop)
      : model_(model), p_(p), on_progress_(on_progress), stop_(std::move(stop)), rng_(p.seed) {}

  Rng& rng() { return rng_; }
  bool exhausted() const {
    return model_.evaluations() >= static_cast<std::size_t>(p_.max_evaluations);
  }

  CostTerms cost(const Topology& t) { return model_.evaluate(t); }
  std::vector<CostTerms> costs(const std::vector<Topology>& ts) { return model_.evaluate(ts); }
  std::vector<Topology> neighbours_of(const Topology& t, int limit) {
    return neighbours(t, model_.relatable(), limit, rng_);
  }

  // The start topology; the best star when the asked one has no finite cost.
  std::pair<Topology, CostTerms> start(Start kind) {
    std::optional<Topology> t;
    if (kind == Start::Given && p_.given) t = *p_.given;
    if (kind == Start::Random) t = random_topology(model_.relatable(), rng_);
    if (t && t->size() == model_.objects()) {
      const CostTerms c = cost(*t);
      if (c.feasible()) return {*t, c};
    }
    return best_star();
  }

  std::pair<Topology, CostTerms> best_star() {
    const auto& stars = model_.star_terms();
    std::size_t best = 0;
    for (std::size_t i = 1; i < stars.size(); ++i) {
      if (stars[i].cost < stars[best].cost) best = i;
    }
    if (stars.empty() || !stars[best].feasible()) {
      const Topology full = Topology::fully_meshed(model_.objects());
      return {full, model_.fully_meshed_terms()};
    }
    return {Topology::star(model_.objects(), static_cast<int>(best)), stars[best]};
  }

  void consider(const Topology& t, const CostTerms& c) {
    if (!best_ || c.cost < best_terms_.cost) {
      best_ = t;
      best_terms_ = c;
    }
  }

  void step(double current) {
    stop_if_requested(stop_);
    ++steps_;
    if (on_progress_) on_progress_({model_.evaluations(), best_terms_.cost, current, steps_});
  }

  SearchResult result() const { return {*best_, best_terms_, model_.evaluations(), steps_}; }
  const SearchParameters& params() const { return p_; }
  std::size_t batch() const { return std::max<std::size_t>(1, model_.concurrency()); }

 private:
  CostModel& model_;
  const SearchParameters& p_;
  const std::function<void(const Progress&)>& on_progress_;
  std::stop_token stop_;
  Rng rng_;
  std::optional<Topology> best_;
  CostTerms best_terms_;
  int steps_ = 0;
};

// Record hunt: take the first neighbour (in the sampled order) cheaper than (1 + δ)·current,
// then δ ← max(0, δ − δ₀/100); stop when none is.
void record_hunt(Walk& w) {
  auto [current, cost] = w.start(w.params().start);
  w.consider(current, cost);
  double delta = w.params().record_delta;
  while (!w.exhausted()) {
    const auto candidates = w.neighbours_of(current, w.params().max_neighbours);
    std::optional<std::size_t> taken;
    std::vector<CostTerms> terms;
    // In small batches, in order: the executor's threads work side by side, and a search that
    // accepts early evaluates little more than it would alone.
    for (std::size_t i = 0; i < candidates.size() && !taken; i += w.batch()) {
      const std::vector<Topology> part(
          candidates.begin() + static_cast<long>(i),
          candidates.begin() + static_cast<long>(std::min(candidates.size(), i + w.batch())));
      const auto c = w.costs(part);
      for (std::size_t k = 0; k < c.size() && !taken; ++k) {
        if (c[k].feasible() && c[k].cost < (1.0 + delta) * cost.cost) taken = i + k;
        terms.push_back(c[k]);
      }
    }
    if (!taken) break;
    current = candidates[*taken];
    cost = terms[*taken];
    w.consider(current, cost);
    delta = std::max(0.0, delta - 0.01 * w.params().record_delta);
    w.step(cost.cost);
  }
}

// Steepest descent over the sampled neighbours, from the start and from `restarts` random ones.
void hill_climbing(Walk& w) {
  for (int run = 0; run <= w.params().restarts && !w.exhausted(); ++run) {
    auto [current, cost] = w.start(run == 0 ? w.params().start : Start::Random);
    w.consider(current, cost);
    while (!w.exhausted()) {
      const auto candidates = w.neighbours_of(current, w.params().max_neighbours);
      const auto terms = w.costs(candidates);
      std::size_t best = candidates.size();
      for (std::size_t i = 0; i < candidates.size(); ++i) {
        if (terms[i].cost < cost.cost &&
            (best == candidates.size() || terms[i].cost < terms[best].cost))
          best = i;
      }
      if (best == candidates.size()) break;
      current = candidates[best];
      cost = terms[best];
      w.consider(current, cost);
      w.step(cost.cost);
    }
  }
}

// Simulated annealing: a random neighbour, taken if cheaper or with probability exp(−Δ/T);
// T cools every few neighbours down to its minimum. The best seen is the result.
void annealing(Walk& w) {
  const auto& p = w.params();
  auto [current, cost] = w.start(p.start);
  w.consider(current, cost);
  double temperature = p.temperature;
  for (int tried = 1; temperature >= p.min_temperature && !w.exhausted(); ++tried) {
    const auto candidates = w.neighbours_of(current, 1);
    if (candidates.empty()) break;
    const CostTerms c = w.cost(candidates.front());
    const double delta = c.cost - cost.cost;
    const double draw = w.rng().uniform_real();  // drawn every time: the sequence stays aligned
    if (c.feasible() && (delta < 0 || draw < std::exp(-delta / temperature))) {
      current = candidates.front();
      cost = c;
      w.consider(current, cost);
    }
    if (tried % p.cooling_every == 0) temperature *= p.cooling;
    w.step(cost.cost);
  }
}

}  // namespace

SearchResult search(CostModel& model, const SearchParameters& params,
                    const std::function<void(const Progress&)>& on_progress, std::stop_token stop) {
  Walk w(model, params, on_progress, std::move(stop));
  switch (params.search) {
    case Search::RecordHunt:
      record_hunt(w);
      break;
    case Search::HillClimbing:
      hill_climbing(w);
      break;
    case Search::Annealing:
      annealing(w);
      break;
  }
  return w.result();
}

std::string_view search_name(Search s) {
  return kSearchNames.name(s);
}

std::optional<Search> search_from(const std::string& name) {
  return kSearchNames.parse(name);
}

std::string_view start_name(Start s) {
  return kStartNames.name(s);
}

std::optional<Start> start_from(const std::string& name) {
  return kStartNames.parse(name);
}

}  // namespace asr::topology
