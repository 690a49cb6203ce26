#include "tests/support/session_matrix.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "robot_adapters/sim/sim_robot.hpp"
#include "storage/database.hpp"
#include "storage/environment_store.hpp"
#include "storage/import/importers.hpp"
#include "storage/import/text_numbers.hpp"
#include "storage/model_store.hpp"
#include "storage/object_type_store.hpp"
#include "storage/scene_store.hpp"

namespace asr::test {

namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kStoryCategories = {"Gedeck_Ende", "gedeck", "Gedeck_Schrank_2",
                                                   "Spuelkorb_3"};

// In front of the lab's table, and across the room at the door looking back.
const std::vector<robot::RobotConfiguration> kLabStarts = {
    {-1.1, -0.34, geometry::deg_to_rad(110), 0, geometry::deg_to_rad(-35)},
    {0.9, -1.04, geometry::deg_to_rad(150), 0, geometry::deg_to_rad(-20)},
};
// Where the breakfast recording's camera stood, and half a metre behind and beside it.
const std::vector<robot::RobotConfiguration> kBreakfastStarts = {
    {0, 0, 0, 0, geometry::deg_to_rad(-30)},
    {-0.5, 0.4, geometry::deg_to_rad(-20), 0, geometry::deg_to_rad(-20)},
};

// The breakfast recording and worlds are in the camera's frame; the demo data lifts them by the
// MILD's head height (data/demo-data.txt).
constexpr double kBreakfastLift = 1.41;

}  // namespace

namespace {

// The oracle: every placement of a missing key that no found object of the key stands near.
std::vector<scene::ObjectObservation> oracle_poses(
    const std::vector<scene::ObjectPlacement>& placements,
    const std::map<ism::MemberKey, int>& missing,
    const std::vector<scene::ObjectObservation>& found) {
  std::vector<scene::ObjectObservation> out;
  for (const auto& p : placements) {
    if (!missing.count(ism::MemberKey{p.type, p.instance_id})) continue;
    const bool near_found = std::any_of(found.begin(), found.end(), [&p](const auto& f) {
      return f.type == p.type && f.instance_id == p.instance_id &&
             (f.pose.position - p.pose.position).norm() < kWrongFoundM;
    });
    if (near_found) continue;
    scene::ObjectObservation o;
    o.type = p.type;
    o.instance_id = p.instance_id;
    o.pose = p.pose;
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace

std::string MatrixResult::describe() const {
  std::ostringstream s;
  s << cell.world << " " << cell.sensing.name << " "
    << (cell.informant == Informant::Ours ? ""
                                          : std::string(kInformantNames.name(cell.informant)) + " ")
    << (cell.rater == ism::Rater::Simple ? "simple" : "apo") << " seed " << cell.seed << " start "
    << cell.start << ": " << search::outcome_name(outcome) << (reason.empty() ? "" : " " + reason)
    << ", " << views << " views, " << found << "/" << placed << " objects"
    << (wrong_found ? ", " + std::to_string(wrong_found) + " wrong" : "")
    << (wrong_rested_on ? " (" + std::to_string(wrong_rested_on) + " rested on)" : "");
  if (!missing.empty()) {
    s << " (missing";
    for (const auto& m : missing) s << " " << m;
    s << ")";
  }
  return s.str();
}

BundledWorlds::BundledWorlds(const std::string& data_dir) {
  const std::string asr = data_dir + "/asr-ros";
  const fs::path db_path =
      fs::temp_directory_path() / ("asr-session-matrix-" + std::to_string(::getpid()) + ".sqlite");
  {
    storage::Database db(db_path.string());
    auto c = db.acquire();
    storage::import_asr_ros_database(*c, asr + "/recordings/story_1.sqlite", {});
    storage::ImportOptions lifted;
    lifted.offset = Eigen::Vector3d(0, 0, kBreakfastLift);
    storage::import_asr_ros_database(*c, asr + "/recordings/breakfast_merge.sqlite", lifted);
    storage::import_path(*c, asr + "/worlds/bounding_box_corners.xml", {});
    storage::import_objects_folder(*c, data_dir + "/asr-ros-objects");
    for (const auto& t : storage::list_object_types(*c)) types_[t.type] = t;
    for (const auto& s : storage::list_categories(*c)) {
      Model m;
      m.recognizer = std::make_unique<ism::Recognizer>(storage::load_model(*c, s.name)->tree,
                                                       ism::Compatibility::AsrRos);
      m.predictor = std::make_unique<prediction::PosePredictor>(m.recognizer->tree());
      m.demonstration = storage::load_category_demonstration(*c, s.name);
      models_.emplace(s.name, std::move(m));
    }
  }
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db_path.string() + suffix);

  const auto map =
      storage::load_ros_map(asr + "/environment/map_labor_manual_rearranged_anteroom.yaml");
  const search::SessionConfig defaults;
  auto world_file = [&](const std::string& file, double lift) {
    auto placements =
        storage::parse_world_xml(storage::read_file(asr + "/worlds/" + file, 1 << 20));
    for (auto& o : placements) o.pose.position.z() += lift;
    return placements;
  };
  auto lab = [&](const std::string& name, const std::string& file,
                 std::vector<search::RequiredScene> required) {
    return SessionWorld{name,
                        world_file(file, 0.0),
                        std::make_shared<const scene::CostGrid>(
                            map, defaults.nbv.occupancy_threshold, defaults.nbv.robot_radius_m,
                            defaults.nbv.inflation_m),
                        kStoryCategories,
                        std::move(required),
                        kLabStarts};
  };
  worlds_.push_back(
      lab("story_1_all_in_schrank", "story_1_all_in_schrank.xml", {{{"Gedeck_Schrank_2"}, 0.85}}));
  // No category can reach 0.85 in story_1 (the knife lies in the basket): success means finding
  // every object.
  worlds_.push_back(lab("story_1", "story_1.xml", {}));
  for (const char* scene : {"scene_a", "scene_b"}) {
    worlds_.push_back({scene,
                       world_file(std::string(scene) + "_correct.xml", kBreakfastLift),
                       nullptr,
                       {"scene_a", "scene_b"},
                       {{{scene}, 0.85}},
                       kBreakfastStarts});
  }
}

BundledWorlds::~BundledWorlds() = default;

const SessionWorld& BundledWorlds::world(const std::string& name) const {
  for (const auto& w : worlds_) {
    if (w.name == name) return w;
  }
  throw std::invalid_argument("no bundled world '" + name + "'");
}

search::SessionConfig BundledWorlds::config(const SessionWorld& w) const {
  search::SessionConfig cfg;
  cfg.required_scenes = w.required;
  cfg.cost_grid = w.cost_grid.get();
  search::apply_object_types(cfg, types_);
  return cfg;
}

MatrixResult BundledWorlds::run(const MatrixCell& cell,
                                void (*tune)(search::SessionConfig&)) const {
  const SessionWorld& w = world(cell.world);
  search::SessionConfig cfg = config(w);
  cfg.seed = cell.seed;
  cfg.recognition.rater = cell.rater;
  if (tune) tune(cfg);
  if (cell.informant == Informant::Uninformed) cfg.mode = search::SearchMode::Direct;
  if (cell.informant == Informant::Oracle) {
    cfg.oracle = [&w](const auto& missing, const auto& found) {
      return oracle_poses(w.placements, missing, found);
    };
  }
  std::vector<search::CategoryModel> categories;
  for (const auto& name : w.categories) {
    const Model& m = models_.at(name);
    categories.push_back({name, m.recognizer.get(), m.predictor.get(), &m.demonstration});
  }
  robot_adapters::SimOptions sim;
  sim.seed = cell.seed;
  sim.detector = cell.sensing.detector;
  sim.motion = cell.sensing.motion;
  robot_adapters::SimRobot robot(w.placements, types_, sim, w.starts.at(cell.start), cfg.cost_grid);
  search::choose_confirmations(cfg.world_model, robot.capabilities());  // as a session does
  search::AsrSession session(std::move(categories), cfg, robot);
  MatrixResult r;
  std::size_t known = 0;
  for (bool more = true; more;) {
    more = session.step();
    for (const std::size_t n = session.world_model().found_objects().size(); known < n; ++known)
      r.new_object_views.push_back(session.statistics().views);
  }
  r.cell = cell;
  if (std::getenv("ASR_SESSION_TRACE")) {  // the events, for a look at one run
    for (const auto& e : session.events()) {
      if (e.kind != search::EventKind::Transition || std::getenv("ASR_SESSION_TRACE")[0] == '2')
        std::fprintf(stderr, "%d %s %s %s\n", e.id, search::event_kind_name(e.kind),
                     e.from_state.c_str(), e.message.c_str());
    }
  }
  r.outcome = session.outcome();
  r.reason = session.reason();
  r.views = session.statistics().views;
  r.robot_seconds = session.statistics().robot_seconds;
  r.placed = w.placements.size();
  const auto found = session.world_model().found_objects();
  for (const auto& p : w.placements) {
    const bool seen = std::any_of(found.begin(), found.end(), [&p](const auto& f) {
      return p.type == f.type && p.instance_id == f.instance_id &&
             (p.pose.position - f.pose.position).norm() < 0.05;
    });
    if (seen)
      ++r.found;
    else
      r.missing.push_back(p.type + "/" + p.instance_id);
  }
  const auto from_placement = [&w](const std::string& type, const std::string& id,
                                   const geometry::Pose& pose) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& p : w.placements) {
      if (p.type == type && p.instance_id == id)
        nearest = std::min(nearest, (p.pose.position - pose.position).norm());
    }
    return nearest;
  };
  for (const auto& f : found) {
    const double nearest = from_placement(f.type, f.instance_id, f.pose);
    if (nearest > kWrongFoundM)
      ++r.wrong_found;
    else
      r.found_error_m.push_back(nearest);
  }
  if (r.outcome == search::Outcome::FoundAllObjects) r.wrong_rested_on = r.wrong_found;
  if (r.outcome == search::Outcome::FoundAllRequiredScenes) {
    for (const auto& g : session.required_scenes()) {
      const auto& best = session.scenes().at(g.best_category).best;
      if (!g.met || !best) continue;
      for (const auto& o : best->objects)
        r.wrong_rested_on += from_placement(o.type, o.instance_id, o.pose) > kWrongFoundM;
    }
  }
  return r;
}

std::vector<Sensing> sensing_variants() {
  using robot_adapters::DetectorPreset;
  const auto original = robot_adapters::detector_preset(DetectorPreset::Original);
  std::vector<Sensing> out(5);
  out[0].name = "perfect";
  out[1].name = "original";
  out[1].detector = original;
  out[2].name = "original x2";
  out[2].detector = original;
  out[2].detector.position_noise_m *= 2;
  out[2].detector.orientation_noise_rad *= 2;
  out[2].detector.invalid_pose_probability *= 2;
  out[3].name = "original + 1% false positives";
  out[3].detector = original;
  out[3].detector.false_positive_rate = 0.01;
  out[4].name = "original + motion noise";
  out[4].detector = original;
  out[4].motion.base_position_noise_m = 0.03;
  out[4].motion.base_orientation_noise_rad = geometry::deg_to_rad(2.0);
  out[4].motion.ptu_noise_rad = geometry::deg_to_rad(0.5);
  return out;
}

std::vector<MatrixCell> full_matrix(const BundledWorlds& worlds) {
  std::vector<MatrixCell> cells;
  for (const auto& w : worlds.worlds()) {
    for (auto rater : {ism::Rater::Simple, ism::Rater::Apo}) {
      for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        for (std::size_t s = 0; s < w.starts.size(); ++s)
          cells.push_back({w.name, rater, seed, s, {}});
      }
    }
  }
  return cells;
}

std::vector<MatrixResult> run_cells(const BundledWorlds& worlds,
                                    const std::vector<MatrixCell>& cells,
                                    void (*tune)(search::SessionConfig&), unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  std::vector<MatrixResult> out(cells.size());
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      for (std::size_t i; (i = next.fetch_add(1)) < cells.size();)
        out[i] = worlds.run(cells[i], tune);
    });
  }
  for (auto& t : pool) t.join();
  return out;
}

}  // namespace asr::test
