#include "engine/prediction/pose_predictor.hpp"

#include <deque>

#include "engine/ism/vote_math.hpp"

namespace asr::prediction {

PosePredictor::PosePredictor(const ism::IsmTree& tree) : tree_(tree) {
  // Breadth-first from the root, children in ascending name order: the first ISM reached
  // that has a key as a real member ends that key's path (Decision §4.1: shortest, not
  // depth-first).
  struct Node {
    std::string ism;
    std::vector<PathStep> prefix;  // steps that lead here
  };
  std::deque<Node> queue{{tree.root, {}}};
  while (!queue.empty()) {
    Node node = std::move(queue.front());
    queue.pop_front();
    const ism::Ism& m = tree.isms.at(node.ism);
    for (const auto& [key, votes] : m.votes) {
      if (tree.is_virtual(key) || paths_.count(key)) continue;
      auto p = node.prefix;
      p.push_back(PathStep{node.ism, key});
      paths_.emplace(key, std::move(p));
    }
    for (const auto& child : tree.children(node.ism)) {
      auto p = node.prefix;
      p.push_back(PathStep{node.ism, ism::MemberKey{child, ""}});
      queue.push_back(Node{child, std::move(p)});
    }
  }
}

const std::vector<PathStep>* PosePredictor::path(const ism::MemberKey& key) const {
  auto it = paths_.find(key);
  return it == paths_.end() ? nullptr : &it->second;
}

void PosePredictor::predict(const geometry::Pose& root_reference, const ism::MemberKey& key, int n,
                            Rng& rng, std::vector<geometry::Pose>& out,
                            std::size_t* compositions) const {
  const auto* p = path(key);
  if (!p || n <= 0) return;
  std::vector<const std::vector<ism::Vote>*> votes;
  for (const auto& step : *p) votes.push_back(&tree_.isms.at(step.ism).votes.at(step.followed));
  for (int i = 0; i < n; ++i) {
    geometry::Pose T = root_reference;
    for (const auto* vs : votes) {
      const ism::Vote& v = (*vs)[static_cast<std::size_t>(rng.uniform_index(vs->size()))];
      T = ism::predicted_member(T, v);
    }
    if (compositions) *compositions += votes.size();
    out.push_back(T);
  }
}

}  // namespace asr::prediction
