#include "engine/ism/ism_model.hpp"

#include <cmath>
#include <functional>
#include <set>

#include "engine/common/check.hpp"
#include "engine/geometry/pose.hpp"

namespace asr::ism {

bool Vote::is_self_vote(double tol) const {
  const auto id = Eigen::Quaterniond::Identity();
  return std::abs(radius) <= tol && geometry::angular_distance(o2r_rot, id) <= 1e-6 &&
         geometry::angular_distance(r2o_rot, id) <= 1e-6;
}

const Ism& IsmTree::root_ism() const {
  auto it = isms.find(root);
  ASR_ASSERT(it != isms.end(), "tree root missing");
  return it->second;
}

std::vector<std::string> IsmTree::children(const std::string& name) const {
  std::set<std::string> out;
  auto it = isms.find(name);
  if (it == isms.end()) return {};
  for (const auto& [key, votes] : it->second.votes) {
    if (is_virtual(key)) out.insert(key.type);
  }
  return {out.begin(), out.end()};
}

int IsmTree::height(const std::string& name) const {
  int h = -1;
  for (const auto& c : children(name)) h = std::max(h, height(c));
  return h + 1;
}

std::map<MemberKey, int> IsmTree::leaf_occurrences() const {
  std::map<MemberKey, int> out;
  for (const auto& [name, m] : isms) {
    for (const auto& [key, votes] : m.votes) {
      if (!is_virtual(key)) ++out[key];
    }
  }
  return out;
}

std::size_t IsmTree::vote_count() const {
  std::size_t n = 0;
  for (const auto& [name, m] : isms) {
    for (const auto& [key, votes] : m.votes) n += votes.size();
  }
  return n;
}

namespace {
bool unit_finite(const Eigen::Quaterniond& q) {
  return q.coeffs().allFinite() && std::abs(q.norm() - 1.0) < 1e-6;
}
}  // namespace

void validate_tree(const IsmTree& tree) {
  ASR_REQUIRE(tree.isms.count(tree.root) == 1, "/root", "root ISM '" + tree.root + "' missing");
  std::map<std::string, std::string> parent;
  for (const auto& [name, m] : tree.isms) {
    const std::string p = "/isms/" + name;
    ASR_REQUIRE(m.name == name, p + "/name", "ISM name mismatch");
    ASR_REQUIRE(m.expected_max_weight >= 1, p + "/expected_max_weight", "must be ≥ 1");
    ASR_REQUIRE(!m.votes.empty(), p + "/votes", "ISM has no members");
    for (const auto& [key, votes] : m.votes) {
      const std::string kp = p + "/members/" + key.type;
      if (tree.is_virtual(key)) {
        ASR_REQUIRE(key.type != tree.root, kp, "the root cannot be a member (cycle)");
        ASR_REQUIRE(key.type != name, kp, "an ISM cannot be its own member (cycle)");
        auto [it, inserted] = parent.emplace(key.type, name);
        ASR_REQUIRE(
            inserted || it->second == name, kp,
            "ISM '" + key.type + "' has two parents ('" + it->second + "', '" + name + "')");
      } else {
        ASR_REQUIRE(!key.type.empty(), kp, "member type must not be empty");
        ASR_REQUIRE(key.type.find("_sub") == std::string::npos, kp,
                    "real member type contains '_sub' but names no ISM of the tree");
      }
      for (std::size_t i = 0; i < votes.size(); ++i) {
        const auto& v = votes[i];
        const std::string vp = kp + "/votes/" + std::to_string(i);
        ASR_REQUIRE(std::isfinite(v.radius) && v.radius >= 0.0, vp + "/radius", "must be ≥ 0");
        ASR_REQUIRE(unit_finite(v.o2r_dir) && unit_finite(v.o2r_rot) && unit_finite(v.r2o_dir) &&
                        unit_finite(v.r2o_rot),
                    vp, "vote quaternions must be finite unit quaternions");
        ASR_REQUIRE(v.snapshot_index >= 0, vp + "/snapshot_index", "must be ≥ 0");
      }
    }
  }
  // Reachability from the root; a cycle not containing the root leaves its ISMs unreachable.
  std::set<std::string> seen;
  std::function<void(const std::string&)> visit = [&](const std::string& n) {
    if (!seen.insert(n).second) return;
    for (const auto& c : tree.children(n)) visit(c);
  };
  visit(tree.root);
  for (const auto& [name, m] : tree.isms) {
    ASR_REQUIRE(seen.count(name), "/isms/" + name, "ISM is not reachable from the root");
  }
}

std::optional<MemberKey> find_self_voting_member(const Ism& ism) {
  for (const auto& [key, votes] : ism.votes) {
    if (votes.empty()) continue;
    bool all = true;
    for (const auto& v : votes) all = all && v.is_self_vote(1e-9);
    if (all) return key;
  }
  return std::nullopt;
}

}  // namespace asr::ism
