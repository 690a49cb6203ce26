#include "engine/ism/vote_math.hpp"

namespace asr::ism {

Vote make_vote(const geometry::Pose& member, const geometry::Pose& reference, int snapshot_index) {
  Vote v;
  v.snapshot_index = snapshot_index;
  const Eigen::Vector3d d = reference.position - member.position;
  const double rho = d.norm();
  v.o2r_rot = (member.orientation.conjugate() * reference.orientation).normalized();
  v.r2o_rot = (reference.orientation.conjugate() * member.orientation).normalized();
  if (rho < 1e-9) {
    v.radius = 0.0;
    return v;  // self-vote: identity directions
  }
  v.radius = rho;
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX();
  v.o2r_dir = geometry::shortest_arc(ex, member.orientation.conjugate() * (d / rho));
  v.r2o_dir = geometry::shortest_arc(ex, reference.orientation.conjugate() * (-d / rho));
  return v;
}

geometry::Pose voted_reference(const geometry::Pose& member, const Vote& v) {
  const Eigen::Vector3d p =
      member.position + v.radius * ((member.orientation * v.o2r_dir) * Eigen::Vector3d::UnitX());
  return geometry::Pose(p, member.orientation * v.o2r_rot);
}

geometry::Pose predicted_member(const geometry::Pose& reference, const Vote& v) {
  const Eigen::Vector3d p = reference.position + v.radius * ((reference.orientation * v.r2o_dir) *
                                                             Eigen::Vector3d::UnitX());
  return geometry::Pose(p, reference.orientation * v.r2o_rot);
}

}  // namespace asr::ism
