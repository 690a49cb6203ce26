#pragma once
// The ISM tree model of one scene category (ALGORITHMS.md §1.5): ISMs (patterns) with an
// expected max weight, a reference member and, per member key (type, instance_id), the
// votes learned from the demonstration. A member whose type is the name of another ISM of
// the tree is a virtual object standing for that child's reference.
#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace asr::ism {

struct MemberKey {
  std::string type;
  std::string instance_id;
  auto operator<=>(const MemberKey&) const = default;
};

struct Vote {
  double radius = 0.0;                                          // |p_r − p_o|, metres
  Eigen::Quaterniond o2r_dir = Eigen::Quaterniond::Identity();  // objectToRefQuat
  Eigen::Quaterniond o2r_rot = Eigen::Quaterniond::Identity();  // objectToRefPoseQuat
  Eigen::Quaterniond r2o_dir = Eigen::Quaterniond::Identity();  // refToObjectQuat
  Eigen::Quaterniond r2o_rot = Eigen::Quaterniond::Identity();  // refToObjectPoseQuat
  int snapshot_index = 0;                                       // asr-ros trackIndex

  // r = 0 and identity rotations: the reference voting for itself.
  bool is_self_vote(double tol = 1e-9) const;
};

struct Ism {
  std::string name;
  int expected_max_weight = 1;
  std::optional<MemberKey> reference;
  std::map<MemberKey, std::vector<Vote>> votes;
};

struct IsmTree {
  std::string root;                 // the category name
  std::map<std::string, Ism> isms;  // by name, the root included

  const Ism& root_ism() const;
  bool is_virtual(const MemberKey& key) const { return isms.count(key.type) > 0; }
  // The names of the child ISMs of `name`, ascending.
  std::vector<std::string> children(const std::string& name) const;
  // 0 for an ISM with only real members, else 1 + the largest child height.
  int height(const std::string& name) const;
  int height() const { return height(root); }
  // The real (leaf) member keys over the whole tree, with their number of occurrences.
  std::map<MemberKey, int> leaf_occurrences() const;
  std::size_t vote_count() const;
};

// Checks that the ISMs form a tree rooted at `root` (§1.5): the root exists, every ISM is
// reachable from it, each child has one parent, there are no cycles, no real member type
// contains "_sub", E ≥ 1, radii are finite and ≥ 0, quaternions are unit and finite.
// Throws InvalidArgument(pointer = "/isms/<name>...", reason).
void validate_tree(const IsmTree& tree);

// The reference member of an ISM as the importer determines it: the member whose votes are
// all self-votes; nullopt if there is none.
std::optional<MemberKey> find_self_voting_member(const Ism& ism);

}  // namespace asr::ism
