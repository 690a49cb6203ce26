#include "engine/topology/topology.hpp"

#include <algorithm>
#include <numeric>

#include "engine/common/error.hpp"

namespace asr::topology {

Topology::Topology(int n)
    : n_(std::max(0, n)), bits_(static_cast<std::size_t>(n_) * (n_ - 1) / 2, '0') {
  if (n_ < 2) bits_.clear();
}

Topology Topology::star(int n, int centre) {
  Topology t(n);
  for (int i = 0; i < n; ++i) {
    if (i != centre) t.set(i, centre, true);
  }
  return t;
}

Topology Topology::fully_meshed(int n) {
  Topology t(n);
  std::fill(t.bits_.begin(), t.bits_.end(), '1');
  return t;
}

std::size_t Topology::index(int a, int b) const {
  if (a > b) std::swap(a, b);
  // Row-major upper triangle: pairs (a, b) with a < b.
  return static_cast<std::size_t>(a) * (2 * n_ - a - 1) / 2 + static_cast<std::size_t>(b - a - 1);
}

bool Topology::has(int a, int b) const {
  return a != b && bits_[index(a, b)] == '1';
}

void Topology::set(int a, int b, bool on) {
  if (a != b) bits_[index(a, b)] = on ? '1' : '0';
}

int Topology::degree(int a) const {
  int d = 0;
  for (int b = 0; b < n_; ++b) d += has(a, b) ? 1 : 0;
  return d;
}

int Topology::relation_count() const {
  return static_cast<int>(std::count(bits_.begin(), bits_.end(), '1'));
}

std::vector<std::pair<int, int>> Topology::relations() const {
  std::vector<std::pair<int, int>> out;
  for (int a = 0; a < n_; ++a) {
    for (int b = a + 1; b < n_; ++b) {
      if (has(a, b)) out.emplace_back(a, b);
    }
  }
  return out;
}

bool Topology::connected() const {
  if (n_ <= 1) return true;
  std::vector<char> seen(static_cast<std::size_t>(n_), 0);
  std::vector<int> stack = {0};
  seen[0] = 1;
  int reached = 1;
  while (!stack.empty()) {
    const int a = stack.back();
    stack.pop_back();
    for (int b = 0; b < n_; ++b) {
      if (!seen[static_cast<std::size_t>(b)] && has(a, b)) {
        seen[static_cast<std::size_t>(b)] = 1;
        ++reached;
        stack.push_back(b);
      }
    }
  }
  return reached == n_;
}

std::vector<std::vector<char>> relatable_pairs(const std::vector<ism::Track>& tracks) {
  const std::size_t n = tracks.size();
  std::vector<std::vector<char>> out(n, std::vector<char>(n, 0));
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      for (std::size_t t = 0; t < tracks[a].poses.size(); ++t) {
        if (tracks[a].poses[t] && tracks[b].poses[t]) {
          out[a][b] = out[b][a] = 1;
          break;
        }
      }
    }
  }
  return out;
}

namespace {

// The ISMs a topology stands for, before they are trained: reference, level and members
// (track indices), in the order they are made (parents before children).
struct PlannedIsm {
  std::string name;
  int reference = 0;
  int level = 1;
  std::vector<int> members;  // the reference included
};

struct Plan {
  std::vector<PlannedIsm> isms;
  std::vector<int> home;      // per track: the ISM it was first placed in
  std::vector<int> child_of;  // per track: the ISM it is the reference of below its home, or -1
};

// The objects by degree (descending), ties by track order.
std::vector<int> ranking(const Topology& t) {
  std::vector<int> order(static_cast<std::size_t>(t.size()));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return t.degree(a) > t.degree(b); });
  return order;
}

Plan plan_isms(const Topology& topology, const std::string& category) {
  const int n = topology.size();
  Topology unused = topology;
  const std::vector<int> order = ranking(topology);
  Plan plan;
  plan.home.assign(static_cast<std::size_t>(n), -1);
  plan.child_of.assign(static_cast<std::size_t>(n), -1);
  // An ISM with `reference`, whose members are it and its partners over unused relations.
  auto expand = [&](const std::string& name, int reference, int level) {
    PlannedIsm m{name, reference, level, {reference}};
    const int index = static_cast<int>(plan.isms.size());
    for (int p : order) {
      if (!unused.has(reference, p)) continue;
      unused.set(reference, p, false);
      m.members.push_back(p);
      if (plan.home[static_cast<std::size_t>(p)] < 0)
        plan.home[static_cast<std::size_t>(p)] = index;
    }
    plan.isms.push_back(std::move(m));
    return index;
  };
  const int root = order.front();
  plan.home[static_cast<std::size_t>(root)] = 0;
  expand(category, root, 1);
  for (int k = 0;; ++k) {
    int next = -1;
    for (int o : order) {
      if (plan.home[static_cast<std::size_t>(o)] >= 0 && unused.degree(o) > 0) {
        next = o;
        break;
      }
    }
    if (next < 0) break;
    const int level =
        plan.isms[static_cast<std::size_t>(plan.home[static_cast<std::size_t>(next)])].level + 1;
    plan.child_of[static_cast<std::size_t>(next)] =
        expand(category + "_sub" + std::to_string(k), next, level);
  }
  return plan;
}

}  // namespace

std::optional<TopologyTree> tree_from_topology(const std::vector<ism::Track>& tracks,
                                               const std::vector<int>& snapshot_index,
                                               const Topology& topology,
                                               const std::string& category, int max_levels) {
  const int n = topology.size();
  if (n == 0 || static_cast<std::size_t>(n) != tracks.size() || !topology.connected())
    return std::nullopt;
  const Plan plan = plan_isms(topology, category);
  TopologyTree out;
  for (const auto& m : plan.isms) out.levels = std::max(out.levels, m.level);
  if (out.levels > max_levels) return std::nullopt;
  out.tree.root = category;
  // Children before parents: a parent's stand-in for a child needs the child's E.
  std::vector<ism::Ism> trained(plan.isms.size());
  for (std::size_t i = plan.isms.size(); i-- > 0;) {
    const PlannedIsm& m = plan.isms[i];
    std::vector<ism::Track> members;
    for (int t : m.members) {
      const auto st = static_cast<std::size_t>(t);
      const int child = plan.child_of[st];
      const bool stand_in = t != m.reference && child >= 0 && plan.home[st] == static_cast<int>(i);
      members.push_back(
          stand_in ? ism::virtual_track(trained[static_cast<std::size_t>(child)], tracks[st])
                   : tracks[st]);
    }
    const ism::MemberKey ref_key = tracks[static_cast<std::size_t>(m.reference)].key;
    std::sort(members.begin(), members.end(),
              [](const ism::Track& a, const ism::Track& b) { return a.key < b.key; });
    std::size_t ref = 0;
    while (members[ref].key != ref_key) ++ref;
    trained[i] = ism::train_ism_with_reference(m.name, members, ref, snapshot_index);
  }
  for (auto& m : trained) {
    std::string name = m.name;
    out.tree.isms.emplace(std::move(name), std::move(m));
  }
  // A relation without common snapshots left a member without votes: the tree then misses an
  // object or a child.
  try {
    ism::validate_tree(out.tree);
  } catch (const InvalidArgument&) {
    return std::nullopt;
  }
  if (out.tree.leaf_occurrences().size() != tracks.size()) return std::nullopt;
  return out;
}

std::vector<std::pair<ism::MemberKey, ism::MemberKey>> modelled_relations(
    const ism::IsmTree& tree) {
  // The real object an ISM member stands for: itself, or a child's reference, followed down.
  auto real = [&](ism::MemberKey k) {
    for (std::size_t depth = 0; tree.is_virtual(k) && depth <= tree.isms.size(); ++depth) {
      const auto& child = tree.isms.at(k.type);
      if (!child.reference) break;
      k = *child.reference;
    }
    return k;
  };
  std::vector<std::pair<ism::MemberKey, ism::MemberKey>> out;
  for (const auto& [name, m] : tree.isms) {
    if (!m.reference) continue;
    const ism::MemberKey ref = real(*m.reference);
    for (const auto& [key, votes] : m.votes) {
      const ism::MemberKey member = real(key);
      if (member == ref) continue;
      out.push_back(member < ref ? std::pair{member, ref} : std::pair{ref, member});
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace asr::topology
