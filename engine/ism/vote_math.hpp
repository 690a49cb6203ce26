#pragma once
// The relative-pose algebra of ISM votes (ALGORITHMS.md §2.2, §3.1, §3.3, §4.2).
#include "engine/geometry/pose.hpp"
#include "engine/ism/ism_model.hpp"

namespace asr::ism {

// The vote of a member at world pose `member` for a reference at world pose `reference`,
// recorded at snapshot t (§2.2).
Vote make_vote(const geometry::Pose& member, const geometry::Pose& reference, int snapshot_index);

// Where a member at `member` votes for the reference: p = p_o + r·R(q_o⊗o2r_dir)·e_x,
// q = q_o⊗o2r_rot (§3.1).
geometry::Pose voted_reference(const geometry::Pose& member, const Vote& v);

// Where the member should be given the reference at `reference` (back-projection §3.3 and
// prediction §4.2): p = p_r + r·R(q_r⊗r2o_dir)·e_x, q = q_r⊗r2o_rot.
geometry::Pose predicted_member(const geometry::Pose& reference, const Vote& v);

}  // namespace asr::ism
