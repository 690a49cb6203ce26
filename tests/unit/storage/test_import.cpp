#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "engine/common/error.hpp"
#include "storage/database.hpp"
#include "storage/environment_store.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/xml_reader.hpp"
#include "storage/model_store.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"
#include "storage/sqlite.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/test_database.hpp"

using namespace asr;
using namespace asr::storage;
using asr::test::asr_ros_data;
using asr::test::asr_ros_objects;
using asr::test::slurp;

namespace {

long long count(Connection& c, const std::string& table) {
  auto st = c.prepare("SELECT COUNT(*) FROM " + table);
  REQUIRE(st.step());
  return st.column_int(0);
}

long long source_count(const std::string& file, const std::string& sql) {
  SqliteConnection src(file, SqliteConnection::Mode::Immutable);
  auto st = src.prepare(sql);
  REQUIRE(st.step());
  return st.column_int(0);
}

}  // namespace

TEST_CASE("story_1.sqlite imports with the documented counts", "[import]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const auto r = import_asr_ros_database(*c, asr_ros_data("recordings/story_1.sqlite"), {});
  CHECK(r.kind == "asr_ros_database");
  CHECK(r.categories.size() == 4);
  CHECK(r.snapshots == 552);
  CHECK(r.observations == 4753);
  CHECK(r.isms == 17);
  CHECK(r.votes == 9884);
  CHECK(count(*c, "snapshots") == 552);
  CHECK(count(*c, "observations") == 4753);
  CHECK(count(*c, "isms") == 17);
  CHECK(count(*c, "ism_votes") == 9884);
  const std::map<std::string, int> expected = {
      {"Gedeck_Ende", 220}, {"gedeck", 112}, {"Gedeck_Schrank_2", 103}, {"Spuelkorb_3", 117}};
  for (const auto& [name, snaps] : expected) {
    const auto s = get_category(*c, name);
    REQUIRE(s);
    CHECK(s->snapshots == snaps);
    CHECK(s->has_model);
    CHECK(s->model_source == "imported");
    const auto model = load_model(*c, name);
    REQUIRE(model);
    CHECK_NOTHROW(ism::validate_tree(model->tree));
    // Every imported ISM has a self-voting reference member.
    for (const auto& [n, m] : model->tree.isms) CHECK(m.reference.has_value());
  }
  // The trees have sub-ISMs: Gedeck_Ende has three.
  CHECK(load_model(*c, "Gedeck_Ende")->tree.isms.size() == 4);
}

TEST_CASE("breakfast_merge.sqlite imports observation for observation", "[import]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const std::string file = asr_ros_data("recordings/breakfast_merge.sqlite");
  const auto r = import_asr_ros_database(*c, file, {});
  CHECK(r.categories == std::vector<std::string>{"scene_a", "scene_b"});
  CHECK(r.snapshots == 40);
  CHECK(r.observations == 180);
  CHECK(r.votes == 180);
  CHECK(r.isms == 2);
  // The first observation of the first set equals the source row (quaternion normalized).
  SqliteConnection src(file, SqliteConnection::Mode::Immutable);
  auto st = src.prepare(
      "SELECT o.type, o.observedId, p.px, p.py, p.pz, p.qw, p.qx, p.qy, p.qz FROM recorded_poses p "
      "JOIN recorded_objects o ON o.id = p.objectId JOIN recorded_sets s ON s.id = p.setId "
      "JOIN recorded_patterns pa ON pa.id = s.patternId WHERE pa.name = 'scene_a' "
      "ORDER BY s.id, p.id LIMIT 1");
  REQUIRE(st.step());
  const auto demo = load_category_demonstration(*c, "scene_a");
  REQUIRE(demo.snapshots.size() == 20);
  const auto& o = demo.snapshots[0][0];
  CHECK(o.type == st.column_text(0));
  CHECK(o.instance_id == st.column_text(1));
  CHECK(o.pose.position.x() == Approx(st.column_double(2)).epsilon(1e-12));
  CHECK(o.pose.position.z() == Approx(st.column_double(4)).epsilon(1e-12));
  const Eigen::Quaterniond q(st.column_double(5), st.column_double(6), st.column_double(7),
                             st.column_double(8));
  CHECK(geometry::angular_distance(o.pose.orientation, q.normalized()) < 1e-9);
  for (const auto& s : demo.snapshots) CHECK(s.size() == 4);
}

TEST_CASE("legacy databases import with the source's counts", "[import]") {
  for (const std::string name : {"experiment_2", "smacks_throne", "levels"}) {
    DYNAMIC_SECTION(name) {
      test::TempDir dir;
      Database db(dir.file("asr.sqlite"));
      auto c = db.acquire();
      const std::string file = asr_ros_data("recordings/legacy/" + name + ".sqlite");
      const auto r = import_asr_ros_database(*c, file, {});
      CHECK(r.snapshots == source_count(file, "SELECT COUNT(*) FROM recorded_sets"));
      CHECK(r.observations == source_count(file, "SELECT COUNT(*) FROM recorded_objects"));
      CHECK(r.isms == source_count(file, "SELECT COUNT(*) FROM model_patterns"));
      CHECK(r.votes == source_count(file, "SELECT COUNT(*) FROM model_votes"));
      CHECK(static_cast<long long>(r.categories.size()) ==
            source_count(file, "SELECT COUNT(*) FROM recorded_patterns"));
      CHECK(r.observations > 0);
      CHECK(r.votes > 0);
    }
  }
}

TEST_CASE("levels.sqlite is an 18-object, 17-level chain", "[import]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  import_asr_ros_database(*c, asr_ros_data("recordings/legacy/levels.sqlite"), {});
  const auto model = load_model(*c, "pattern0");
  REQUIRE(model);
  CHECK(model->tree.isms.size() == 17);
  CHECK(model->tree.height() == 16);  // 17 levels: heights 0 … 16
  CHECK(model->tree.leaf_occurrences().size() == 18);
  CHECK(model->tree.root_ism().expected_max_weight == 18);
}

TEST_CASE("re-importing skips present categories, replace rebuilds without duplicates",
          "[import]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const std::string file = asr_ros_data("recordings/breakfast_merge.sqlite");
  import_asr_ros_database(*c, file, {});
  const auto again = import_asr_ros_database(*c, file, {});
  CHECK(again.categories.empty());
  CHECK(again.skipped == std::vector<std::string>{"scene_a", "scene_b"});
  CHECK(count(*c, "observations") == 180);
  CHECK(count(*c, "ism_votes") == 180);
  ImportOptions replace;
  replace.replace = true;
  const auto rep = import_asr_ros_database(*c, file, replace);
  CHECK(rep.categories.size() == 2);
  CHECK(count(*c, "scene_categories") == 2);
  CHECK(count(*c, "observations") == 180);
  CHECK(count(*c, "ism_votes") == 180);
}

TEST_CASE("office2016 has recordings only", "[import]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const auto r = import_asr_ros_database(*c, asr_ros_data("recordings/office2016.sqlite"), {});
  CHECK(r.categories == std::vector<std::string>{"office2016"});
  CHECK(r.snapshots == 51);
  CHECK(r.isms == 0);
  CHECK_FALSE(get_category(*c, "office2016")->has_model);
}

TEST_CASE("corrupt, truncated and foreign files are rejected and store nothing", "[import]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const std::string story = slurp(asr_ros_data("recordings/story_1.sqlite"));
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"text.sqlite", "definitely not a database"},
      {"truncated.sqlite", story.substr(0, 40000)},
      {"garbled.sqlite",
       [&] {
         std::string s = story;
         for (std::size_t i = 4096; i < s.size(); i += 97) s[i] = static_cast<char>(s[i] ^ 0x5a);
         return s;
       }()},
  };
  for (const auto& [name, bytes] : cases) {
    std::ofstream(dir.file(name), std::ios::binary) << bytes;
    CHECK_THROWS_AS(import_asr_ros_database(*c, dir.file(name), {}), InvalidArgument);
  }
  // A valid SQLite file without the asr-ros tables.
  {
    SqliteConnection other(dir.file("other.sqlite"));
    other.exec("CREATE TABLE foo(x)");
  }
  CHECK_THROWS_AS(import_asr_ros_database(*c, dir.file("other.sqlite"), {}), InvalidArgument);
  CHECK(count(*c, "scene_categories") == 0);
  CHECK(count(*c, "observations") == 0);
  CHECK(count(*c, "ism_votes") == 0);
}

TEST_CASE("world files become environment object placements", "[import]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const std::string xml = slurp(asr_ros_data("worlds/story_1.xml"));
  std::size_t objects = 0;
  for (auto p = xml.find("<Object "); p != std::string::npos; p = xml.find("<Object ", p + 1))
    ++objects;
  const auto r = import_world_xml(*c, xml, "story_1");
  CHECK(r.environments == std::vector<std::string>{"story_1"});
  auto env = get_environment(*c, "story_1");
  REQUIRE(env);
  CHECK(env->objects.size() == objects);
  CHECK(objects > 5);
  const auto& cup = env->objects[0];
  CHECK(cup.type == "Cup");
  CHECK(cup.instance_id == "011021054100");
  CHECK(cup.pose.position.x() == Approx(-1.2902));
  CHECK(cup.pose.orientation.w() == Approx(0.721985).epsilon(1e-5));
  // Importing again replaces the placements: no duplicates.
  import_world_xml(*c, xml, "story_1");
  CHECK(get_environment(*c, "story_1")->objects.size() == objects);
}

TEST_CASE("euler world angles are degrees composed X*Y*Z", "[import]") {
  const auto placements = parse_world_xml(
      "<Objects><Object type=\"Smacks\" id=\"0\" angles=\"euler\"> 1, 2, 3, 90, 0, 90 </Object>"
      "</Objects>");
  REQUIRE(placements.size() == 1);
  const auto& q = placements[0].pose.orientation;
  CHECK((q * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitZ()).norm() < 1e-9);
  CHECK(placements[0].pose.position.z() == 3.0);
  CHECK_THROWS_AS(
      parse_world_xml("<Objects><Object type=\"A\" angles=\"euler\">1,2,3</Object></Objects>"),
      InvalidArgument);
  CHECK_THROWS_AS(parse_world_xml("<Objects><Object type=\"A\">1,2,3,0,0,0,0</Object></Objects>"),
                  InvalidArgument);  // zero quaternion
  CHECK_THROWS_AS(parse_world_xml("<Objects><Object type=\"A\">1,2,x,1,0,0,0</Object></Objects>"),
                  InvalidArgument);
}

TEST_CASE("bounding boxes and lines of sight become object types", "[import]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const auto r =
      import_bounding_boxes_xml(*c, slurp(asr_ros_data("worlds/bounding_box_corners.xml")));
  CHECK(r.object_types == std::vector<std::string>{"CoffeeBox", "PlateDeep", "Cup"});
  auto plate = get_object_type(*c, "PlateDeep");
  REQUIRE(plate);
  REQUIRE(plate->bounding_box);
  CHECK((*plate->bounding_box)[0].x() == Approx(-0.15990952118519242));
  CHECK_FALSE(plate->lines_of_sight.has_value());

  const std::string objects = asr_ros_objects();
  const auto lr = import_objects_folder(*c, objects);
  std::set<std::string> dirs_with_nv;
  for (const auto& e : std::filesystem::recursive_directory_iterator(objects)) {
    if (!e.is_directory()) continue;
    for (const auto& f : std::filesystem::directory_iterator(e.path())) {
      if (f.path().filename().string().ends_with(".nv.txt") &&
          std::filesystem::file_size(f.path()) > 0) {
        dirs_with_nv.insert(e.path().filename().string());
        break;
      }
    }
  }
  CHECK(lr.object_types.size() == dirs_with_nv.size());
  // Smacks is in textured_objects (9 lines) and descriptor_objects (18): recognizers.xml lists
  // textured first.
  CHECK(get_object_type(*c, "Smacks")->lines_of_sight->size() ==
        parse_lines_of_sight(slurp(objects + "/textured_objects/Smacks/normals.nv.txt")).size());
  CHECK(std::find(lr.skipped.begin(), lr.skipped.end(), "CupAngled") != lr.skipped.end());
  auto cup = get_object_type(*c, "Cup");
  REQUIRE(cup);
  REQUIRE(cup->lines_of_sight);
  REQUIRE(cup->bounding_box);  // kept from the box import
  // Cup/Cup.nv.txt is preferred over Cup_gedeck_schrank_2.nv.txt.
  const auto expected =
      parse_lines_of_sight(slurp(objects + "/segmentable_objects/Cup/Cup.nv.txt"));
  CHECK(cup->lines_of_sight->size() == expected.size());
  CHECK(cup->rotation_invariant);
  for (const auto& l : *cup->lines_of_sight) CHECK(l.norm() == Approx(1.0));
  // Import again: nothing new, same content.
  import_objects_folder(*c, objects);
  CHECK(static_cast<std::size_t>(count(*c, "object_types")) == list_object_types(*c).size());
  CHECK(get_object_type(*c, "Cup")->lines_of_sight->size() == expected.size());
}

TEST_CASE("lines-of-sight text format", "[import]") {
  const auto l = parse_lines_of_sight("0,0,-1;0,0.5,-0.866;\n");
  REQUIRE(l.size() == 2);
  CHECK(l[1].norm() == Approx(1.0));
  CHECK_THROWS_AS(parse_lines_of_sight("0,0;1,0,0"), InvalidArgument);
  CHECK_THROWS_AS(parse_lines_of_sight("0,0,0"), InvalidArgument);
  CHECK_THROWS_AS(parse_lines_of_sight(""), InvalidArgument);
  CHECK_THROWS_AS(parse_lines_of_sight("nan,0,1"), InvalidArgument);
}

TEST_CASE("the lab map loads with ROS conventions", "[import]") {
  const std::string yaml = asr_ros_data("environment/map_labor_manual_rearranged_anteroom.yaml");
  const auto g = load_ros_map(yaml);
  CHECK(g.width == 500);
  CHECK(g.height == 500);
  CHECK(g.resolution_m == Approx(0.01384));
  CHECK(g.origin_x_m == Approx(-3.0));
  CHECK(g.origin_y_m == Approx(-3.0));
  std::map<int, int> histogram;
  for (auto v : g.cells) ++histogram[v];
  for (const auto& [v, n] : histogram) CHECK((v == -1 || v == 0 || v == 100));
  CHECK(histogram[0] > 1000);
  CHECK(histogram[100] > 100);
  // Image row 0 is the top of the map: compare with the raw PGM pixel of the top-left corner.
  const std::string pgm =
      slurp(asr_ros_data("environment/map_labor_manual_rearranged_anteroom.pgm"));
  const auto data_start = pgm.size() - 500u * 500u;
  const int top_left = static_cast<unsigned char>(pgm[data_start]);
  const double p = 1.0 - top_left / 255.0;
  const int expected = p > 0.65 ? 100 : (p < 0.196 ? 0 : -1);
  CHECK(g.cells[499u * 500u] == expected);

  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  import_ros_map(*c, yaml, "lab");
  import_world_xml(*c, slurp(asr_ros_data("worlds/story_1.xml")), "lab");
  auto env = get_environment(*c, "lab");
  REQUIRE(env);
  CHECK(env->occupancy.has_value());  // kept when the world was added
  CHECK(!env->objects.empty());
}

TEST_CASE("import kinds are detected from name and content", "[import]") {
  CHECK(detect_import_kind("x.bin", std::string("SQLite format 3\0rest", 20)) ==
        "asr_ros_database");
  CHECK(detect_import_kind(
            "w.xml", "<Objects><Object type=\"Cup\" id=\"1\" angles=\"quaternion\">") == "world");
  CHECK(detect_import_kind("b.xml", "<Objects><Object type=\"Cup\">1 2 3") == "bounding_boxes");
  CHECK(detect_import_kind("Cup.nv.txt", "0,0,1") == "lines_of_sight");
  CHECK(detect_import_kind("map.yaml", "image: a.pgm") == "ros_map");
  CHECK(detect_import_kind("notes.txt", "hello").empty());
}

TEST_CASE("the XML reader is strict", "[import]") {
  const auto e =
      storage::xml::parse("<?xml version=\"1.0\"?><!-- c --><a x='1' y=\"&amp;\"><b/>t&lt;</a>");
  CHECK(e.name == "a");
  CHECK(*e.attribute("y") == "&");
  CHECK(e.children.size() == 1);
  CHECK(e.text == "t<");
  CHECK_THROWS_AS(storage::xml::parse("<a><b></a>"), InvalidArgument);
  CHECK_THROWS_AS(storage::xml::parse("<a>"), InvalidArgument);
  CHECK_THROWS_AS(storage::xml::parse("<a></a><b/>"), InvalidArgument);
  CHECK_THROWS_AS(storage::xml::parse("<a x=1></a>"), InvalidArgument);
  CHECK_THROWS_AS(storage::xml::parse(""), InvalidArgument);
  std::string deep;
  for (int i = 0; i < 100; ++i) deep += "<a>";
  for (int i = 0; i < 100; ++i) deep += "</a>";
  CHECK_THROWS_AS(storage::xml::parse(deep), InvalidArgument);
  std::string shallow;  // exactly the limit is fine
  for (int i = 0; i < storage::xml::kMaxDepth; ++i) shallow += "<a>";
  for (int i = 0; i < storage::xml::kMaxDepth; ++i) shallow += "</a>";
  CHECK(storage::xml::parse(shallow).name == "a");
}

TEST_CASE("the XML reader understands character references and CDATA", "[import]") {
  const auto e = storage::xml::parse("<a n=\"&#67;up&#x21;\">1&#32;2<![CDATA[ <3> ]]></a>");
  CHECK(*e.attribute("n") == "Cup!");
  CHECK(e.text == "1 2 <3> ");
}

TEST_CASE("the XML reader never expands a DTD's entities", "[import]") {
  // The classic entity bomb: ten levels of ten references each. Skipped unread, the reference
  // stays text of a few bytes.
  std::string doc = "<?xml version=\"1.0\"?><!DOCTYPE a [<!ENTITY l0 \"lol\">";
  for (int i = 1; i < 10; ++i) {
    doc += "<!ENTITY l" + std::to_string(i) + " \"";
    for (int k = 0; k < 10; ++k) doc += "&l" + std::to_string(i - 1) + ";";
    doc += "\">";
  }
  doc += "]><a>&l9;</a>";
  const auto e = storage::xml::parse(doc);
  CHECK(e.name == "a");
  CHECK(e.text.size() < 16);
}

// Found by tests/fuzz/fuzz_ros_map: an ASCII (P2) map whose samples are not numbers made
// std::stoi throw past the importer (a 500 over HTTP, "stoi" on the command line).
TEST_CASE("regression: a P2 map with non-numeric or too large samples is a clean error",
          "[import][fuzz]") {
  test::TempDir dir;
  std::ofstream(dir.file("m.yaml")) << "image: m.pgm\nresolution: 0.05\norigin: [-0.0, -4.0, 0.0]\n"
                                    << "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  for (const std::string& body :
       {std::string("P2\n4 3\n255\n\xfe\x00\xcd\xfe\xff\x06", 18),
        std::string("P2\n2 1\n255\n12 abc\n"), std::string("P2\n2 1\n255\n12 256\n")}) {
    std::ofstream(dir.file("m.pgm"), std::ios::binary) << body;
    CHECK_THROWS_AS(load_ros_map(dir.file("m.yaml")), InvalidArgument);
  }
  std::ofstream(dir.file("m.pgm"), std::ios::binary) << "P2\n2 1\n255\n0 255\n";
  CHECK(load_ros_map(dir.file("m.yaml")).cells.size() == 2);
}

TEST_CASE("an import stops when asked and stores nothing, categories per import are capped",
          "[import]") {
  ASR_FOR_EACH_BACKEND(dir, location);
  Database db(location);
  auto c = db.acquire();
  const std::string file = asr_ros_data("recordings/breakfast_merge.sqlite");
  std::stop_source stop;
  stop.request_stop();
  ImportOptions stopped;
  stopped.stop = stop.get_token();
  CHECK_THROWS_AS(import_asr_ros_database(*c, file, stopped), Cancelled);
  CHECK(count(*c, "scene_categories") == 0);
  // A copy of the recording with 1001 more (empty) patterns than an import may hold.
  const std::string many = dir.file("many.sqlite");
  std::filesystem::copy_file(file, many);
  {
    SqliteConnection w(many);
    for (std::size_t i = 0; i <= kMaxCategoriesPerImport; ++i)
      w.exec("INSERT INTO recorded_patterns (name) VALUES ('extra_" + std::to_string(i) + "')");
  }
  try {
    import_asr_ros_database(*c, many, {});
    FAIL("imported more categories than the cap");
  } catch (const InvalidArgument& e) {
    CHECK(std::string(e.what()).find("at most 1000") != std::string::npos);
  }
  CHECK(count(*c, "scene_categories") == 0);
  // Unstopped and within the cap, the same recording imports.
  CHECK(!import_asr_ros_database(*c, file, {}).categories.empty());
}
