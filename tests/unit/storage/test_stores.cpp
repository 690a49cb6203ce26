#include <catch2/catch.hpp>

#include "engine/common/error.hpp"
#include "storage/database.hpp"
#include "storage/environment_store.hpp"
#include "storage/model_store.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/test_database.hpp"

using namespace asr;
using namespace asr::storage;

namespace {
scene::ObjectObservation obs(const std::string& type, double x, double angle) {
  scene::ObjectObservation o;
  o.type = type;
  o.instance_id = type + "-id";
  o.pose = geometry::Pose(Eigen::Vector3d(x, 2 * x, -x),
                          Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY())));
  o.confidence = 0.5;
  o.weight = 2.0;
  return o;
}
}  // namespace

TEST_CASE("object types round-trip, defaults stay defaults", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  scene::ObjectTypeInfo cup;
  cup.type = "Cup";
  cup.lines_of_sight = std::vector<Eigen::Vector3d>{{0, 0, -1}, {0, 1, 0}};
  cup.detection_seconds = 2.5;
  cup.mesh = "cup.dae";
  cup.rotation_invariant = true;
  CHECK(put_object_type(*c, cup));
  CHECK_FALSE(put_object_type(*c, cup));  // replaced, not new
  auto back = get_object_type(*c, "Cup");
  REQUIRE(back);
  REQUIRE(back->lines_of_sight);
  CHECK(back->lines_of_sight->size() == 2);
  CHECK(((*back->lines_of_sight)[1] - Eigen::Vector3d(0, 1, 0)).norm() == 0.0);
  CHECK_FALSE(back->bounding_box.has_value());
  CHECK(back->detection_seconds == 2.5);
  CHECK(back->mesh == "cup.dae");
  CHECK(back->rotation_invariant);
  CHECK(upsert_bounding_box(*c, "Cup", scene::cube_corners(0.1)) == false);
  back = get_object_type(*c, "Cup");
  REQUIRE(back->bounding_box);
  CHECK(back->lines_of_sight->size() == 2);  // the other field is kept
  CHECK(list_object_types(*c).size() == 1);
  CHECK(delete_object_type(*c, "Cup"));
  CHECK_FALSE(delete_object_type(*c, "Cup"));
  CHECK_FALSE(get_object_type(*c, "Cup"));
}

TEST_CASE("categories and demonstrations keep snapshot order and every field", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const auto cat = create_category(*c, "setting", "a table");
  CHECK_THROWS_AS(create_category(*c, "setting", ""), Conflict);
  std::vector<scene::Snapshot> snaps;
  for (int t = 0; t < 5; ++t) {
    snaps.push_back({obs("Cup", t * 0.1, t * 0.2), obs("Plate", -t * 0.1, 0.1)});
  }
  snaps.push_back({});  // an empty snapshot keeps its index
  snaps.push_back({obs("Knife", 1.0, 0.0)});
  const auto id = add_demonstration(*c, cat, snaps, "test");
  const auto back = load_snapshots(*c, id);
  REQUIRE(back.size() == snaps.size());
  for (std::size_t t = 0; t < snaps.size(); ++t) {
    REQUIRE(back[t].size() == snaps[t].size());
    for (std::size_t k = 0; k < snaps[t].size(); ++k) {
      CHECK(back[t][k].type == snaps[t][k].type);
      CHECK(back[t][k].instance_id == snaps[t][k].instance_id);
      CHECK(back[t][k].pose.is_approx(snaps[t][k].pose, 1e-12, 1e-9));
      CHECK(back[t][k].confidence == 0.5);
      CHECK(back[t][k].weight == 2.0);
    }
  }
  const auto s = get_category(*c, "setting");
  REQUIRE(s);
  CHECK(s->demonstrations == 1);
  CHECK(s->snapshots == 7);
  CHECK(s->observations == 11);
  CHECK_FALSE(s->has_model);
  add_demonstration(*c, cat, {snaps[0]}, "second");
  CHECK(load_category_demonstration(*c, "setting").snapshots.size() == 8);
  CHECK(delete_demonstration(*c, "setting", id));
  CHECK_FALSE(delete_demonstration(*c, "other", id));
  CHECK(get_category(*c, "setting")->snapshots == 1);
  CHECK(delete_category(*c, "setting"));
  auto st = c->prepare("SELECT COUNT(*) FROM observations");
  REQUIRE(st.step());
  CHECK(st.column_int(0) == 0);  // cascaded
}

TEST_CASE("models round-trip vote for vote", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const auto cat = create_category(*c, "scene", "");
  ism::IsmTree t;
  t.root = "scene";
  ism::Ism root;
  root.name = "scene";
  root.expected_max_weight = 3;
  root.reference = ism::MemberKey{"Cup", "1"};
  ism::Vote self;
  root.votes[{"Cup", "1"}].push_back(self);
  ism::Vote v;
  v.radius = 0.25;
  v.o2r_dir = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()));
  v.o2r_rot = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  v.r2o_dir = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  v.r2o_rot = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()));
  v.snapshot_index = 7;
  root.votes[{"Plate", ""}].push_back(v);
  t.isms["scene"] = root;
  save_model(*c, cat, t, "learned", "{}");
  auto rec = load_model(*c, "scene");
  REQUIRE(rec);
  CHECK(rec->source == "learned");
  CHECK(rec->tree.root == "scene");
  const auto& m = rec->tree.isms.at("scene");
  CHECK(m.expected_max_weight == 3);
  REQUIRE(m.reference);
  CHECK(m.reference->instance_id == "1");
  const auto& back = m.votes.at({"Plate", ""}).at(0);
  CHECK(back.radius == 0.25);
  CHECK(back.snapshot_index == 7);
  CHECK(back.o2r_dir.coeffs() == v.o2r_dir.coeffs());
  CHECK(back.o2r_rot.coeffs() == v.o2r_rot.coeffs());
  CHECK(back.r2o_dir.coeffs() == v.r2o_dir.coeffs());
  CHECK(back.r2o_rot.coeffs() == v.r2o_rot.coeffs());
  CHECK(get_category(*c, "scene")->has_model);
  save_model(*c, cat, t, "imported", "");  // replaces
  CHECK(load_model(*c, "scene")->source == "imported");
  CHECK(delete_model(*c, "scene"));
  CHECK_FALSE(load_model(*c, "scene"));
}

TEST_CASE("environments round-trip and replace", "[storage]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  scene::Environment env;
  env.name = "lab";
  scene::OccupancyGrid g;
  g.resolution_m = 0.05;
  g.origin_x_m = -3;
  g.origin_y_m = -2;
  g.width = 3;
  g.height = 2;
  g.cells = {0, 100, -1, 0, 50, 0};
  env.occupancy = g;
  env.furniture.push_back({"table", geometry::Pose(), Eigen::Vector3d(0.5, 0.4, 0.375)});
  env.objects.push_back({"Cup", "1",
                         geometry::Pose(Eigen::Vector3d(1, 2, 0.8), Eigen::Quaterniond::Identity()),
                         "m"});
  CHECK(put_environment(*c, env));
  CHECK_FALSE(put_environment(*c, env));
  auto back = get_environment(*c, "lab");
  REQUIRE(back);
  REQUIRE(back->occupancy);
  CHECK(back->occupancy->cells == g.cells);
  CHECK(back->occupancy->origin_x_m == -3);
  CHECK(back->furniture.size() == 1);
  CHECK(back->furniture[0].half_extents_m.z() == 0.375);
  CHECK(back->objects.size() == 1);
  CHECK(back->objects[0].pose.position.y() == 2);
  const auto list = list_environments(*c);
  REQUIRE(list.size() == 1);
  CHECK(list[0].objects == 1);
  CHECK(list[0].grid_width == 3);
  CHECK(delete_environment(*c, "lab"));
  CHECK_FALSE(get_environment(*c, "lab"));
}
