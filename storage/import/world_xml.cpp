// Import of asr-ros fake-object-recognition world files (ALGORITHMS.md §11.3).
#include "engine/common/error.hpp"
#include "engine/geometry/pose.hpp"
#include "engine/scene/observation.hpp"
#include "storage/environment_store.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/text_numbers.hpp"
#include "storage/import/xml_reader.hpp"

namespace asr::storage {

std::vector<scene::ObjectPlacement> parse_world_xml(std::string_view text) {
  const auto root = xml::parse(text);
  if (root.name != "Objects") throw InvalidArgument("/", "root element must be <Objects>");
  std::vector<scene::ObjectPlacement> out;
  for (std::size_t i = 0; i < root.children.size(); ++i) {
    const auto& e = root.children[i];
    const std::string where = "Object " + std::to_string(i);
    if (e.name != "Object") throw InvalidArgument("/", where + ": expected <Object>");
    scene::ObjectPlacement p;
    const auto* type = e.attribute("type");
    if (!type) throw InvalidArgument("/", where + ": missing attribute 'type'");
    p.type = *type;
    scene::validate_identifier(p.type, "/type");
    if (const auto* id = e.attribute("id")) p.instance_id = *id;
    if (const auto* mesh = e.attribute("mesh")) p.mesh = *mesh;
    const auto* angles = e.attribute("angles");
    const std::string mode = angles ? *angles : "quaternion";
    const auto n = parse_numbers(e.text, ",", where + " (" + p.type + ")");
    const Eigen::Vector3d pos =
        n.size() >= 3 ? Eigen::Vector3d(n[0], n[1], n[2]) : Eigen::Vector3d::Zero();
    if (mode == "quaternion") {
      if (n.size() != 7) {
        throw InvalidArgument("/", where + " (" + p.type + "): expected x,y,z,qw,qx,qy,qz");
      }
      auto q = geometry::normalized_quaternion(n[3], n[4], n[5], n[6]);
      if (!q) throw InvalidArgument("/", where + " (" + p.type + "): zero quaternion");
      p.pose = geometry::Pose(pos, *q);
    } else if (mode == "euler") {
      if (n.size() != 6) {
        throw InvalidArgument("/", where + " (" + p.type + "): expected x,y,z,a,b,c (degrees)");
      }
      p.pose = geometry::Pose(pos, geometry::from_euler_xyz_deg(n[3], n[4], n[5]));
    } else {
      throw InvalidArgument("/",
                            where + ": angles must be 'quaternion' or 'euler', got '" + mode + "'");
    }
    out.push_back(std::move(p));
  }
  return out;
}

ImportReport import_world_xml(Connection& target, std::string_view text,
                              const std::string& environment, const Eigen::Vector3d& offset) {
  scene::validate_identifier(environment, "/environment");
  auto objects = parse_world_xml(text);
  for (auto& o : objects) o.pose.position += offset;
  Transaction tx(target);
  auto env = get_environment(target, environment).value_or(scene::Environment{});
  env.name = environment;
  env.objects = std::move(objects);
  scene::validate_environment(env);
  put_environment(target, env);
  tx.commit();
  ImportReport r;
  r.kind = "world";
  r.environments.push_back(environment);
  return r;
}

}  // namespace asr::storage
