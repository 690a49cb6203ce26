#include <catch2/catch.hpp>

#include "engine/common/error.hpp"
#include "engine/ism/ism_model.hpp"

using namespace asr;
using namespace asr::ism;

namespace {
Vote vote(double r) {
  Vote v;
  v.radius = r;
  if (r > 0) v.o2r_rot = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  return v;
}
Ism make_ism(const std::string& name, std::vector<std::string> members, int e) {
  Ism m;
  m.name = name;
  m.expected_max_weight = e;
  for (std::size_t i = 0; i < members.size(); ++i) {
    m.votes[MemberKey{members[i], ""}].push_back(vote(i == 0 ? 0.0 : 0.5));
  }
  return m;
}
IsmTree two_level() {
  IsmTree t;
  t.root = "scene";
  t.isms["scene"] = make_ism("scene", {"scene_sub0", "Cup"}, 3);
  t.isms["scene_sub0"] = make_ism("scene_sub0", {"Plate", "Knife"}, 2);
  return t;
}
}  // namespace

TEST_CASE("tree structure helpers", "[ism]") {
  const IsmTree t = two_level();
  CHECK_NOTHROW(validate_tree(t));
  CHECK(t.children("scene") == std::vector<std::string>{"scene_sub0"});
  CHECK(t.height() == 1);
  CHECK(t.height("scene_sub0") == 0);
  CHECK(t.is_virtual(MemberKey{"scene_sub0", ""}));
  CHECK_FALSE(t.is_virtual(MemberKey{"Cup", ""}));
  CHECK(t.leaf_occurrences().size() == 3);
  CHECK(t.vote_count() == 4);
  const auto ref = find_self_voting_member(t.isms.at("scene_sub0"));
  REQUIRE(ref.has_value());
  CHECK(ref->type == "Plate");
}

TEST_CASE("tree validation rejects cycles, two parents, unreachable ISMs, _sub leaves", "[ism]") {
  {
    IsmTree t = two_level();
    t.isms["scene_sub0"].votes[MemberKey{"scene", ""}].push_back(vote(0.2));  // cycle via root
    CHECK_THROWS_AS(validate_tree(t), InvalidArgument);
  }
  {
    IsmTree t = two_level();
    t.isms["scene_sub1"] = make_ism("scene_sub1", {"Fork", "scene_sub0"}, 2);
    t.isms["scene"].votes[MemberKey{"scene_sub1", ""}].push_back(vote(0.1));
    CHECK_THROWS_AS(validate_tree(t), InvalidArgument);  // scene_sub0 has two parents
  }
  {
    IsmTree t = two_level();
    t.isms["scene_sub5"] = make_ism("scene_sub5", {"A", "scene_sub6"}, 2);
    t.isms["scene_sub6"] = make_ism("scene_sub6", {"B", "scene_sub5"}, 2);
    CHECK_THROWS_AS(validate_tree(t), InvalidArgument);  // a detached cycle
  }
  {
    IsmTree t = two_level();
    t.isms["scene"].votes[MemberKey{"other_sub3", ""}].push_back(vote(0.1));
    CHECK_THROWS_AS(validate_tree(t), InvalidArgument);  // "_sub" in a real type
  }
  {
    IsmTree t = two_level();
    t.isms["scene"].votes[MemberKey{"Cup", ""}][0].o2r_dir = Eigen::Quaterniond(0, 0, 0, 0);
    CHECK_THROWS_AS(validate_tree(t), InvalidArgument);  // zero quaternion
  }
  {
    IsmTree t = two_level();
    t.root = "missing";
    CHECK_THROWS_AS(validate_tree(t), InvalidArgument);
  }
}
