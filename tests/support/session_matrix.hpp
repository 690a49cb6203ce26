#pragma once
// The bundled worlds as ASR session scenarios, for the session matrix (bench_session_matrix and
// the component test): every world with the categories to decide on, the predicate it can
// satisfy and two start poses, loaded from data/ the way `make run` seeds it.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/common/enum_names.hpp"
#include "engine/ism/recognizer.hpp"
#include "engine/prediction/pose_predictor.hpp"
#include "engine/search/asr_session.hpp"
#include "robot_adapters/sim/sensing.hpp"

namespace asr::test {

struct SessionWorld {
  std::string name;  // the environment's name in the demo data
  std::vector<scene::ObjectPlacement> placements;
  std::shared_ptr<const scene::CostGrid> cost_grid;  // null: no map
  std::vector<std::string> categories;
  std::vector<search::RequiredScene> required;
  std::vector<robot::RobotConfiguration> starts;
};

// How the simulated MILD senses and moves in a run (sensing.hpp); perfect by default.
struct Sensing {
  std::string name = "perfect";
  robot_adapters::DetectorModel detector;
  robot_adapters::MotionModel motion;
};

// Who tells the planner where to look: our recognition and prediction; an oracle that knows
// where the missing objects are (the planner's lower bound); nobody (uninformed search alone).
enum class Informant { Ours, Oracle, Uninformed };
inline constexpr EnumNames<Informant, 3> kInformantNames{{{
    {Informant::Ours, "ours"},
    {Informant::Oracle, "oracle"},
    {Informant::Uninformed, "uninformed"},
}}};

struct MatrixCell {
  std::string world;
  ism::Rater rater = ism::Rater::Apo;
  std::uint64_t seed = 1;
  std::size_t start = 0;
  Sensing sensing;
  Informant informant = Informant::Ours;
};

struct MatrixResult {
  MatrixCell cell;
  search::Outcome outcome = search::Outcome::None;
  std::string reason;
  int views = 0;
  double robot_seconds = 0.0;
  std::size_t found = 0;              // objects found that the world placed
  std::size_t placed = 0;             // objects the world placed
  std::vector<int> new_object_views;  // the view count at which each object became found
  std::vector<std::string> missing;   // "type/id" of the placed objects not found
  // Found objects: how far each lies from where the world placed its key (the nearest
  // placement), and those farther than kWrongFoundM from every one (a false positive or an
  // invalid pose taken for the object).
  std::vector<double> found_error_m;
  std::size_t wrong_found = 0;
  // Of those, the ones the success rests on: with every object found, all of them; with the
  // required scenes, the objects matched in each met group's best instance. A wrong object
  // elsewhere (a false positive beside a scene that holds without it) leaves the success true.
  std::size_t wrong_rested_on = 0;
  bool success() const {
    return outcome == search::Outcome::FoundAllObjects ||
           outcome == search::Outcome::FoundAllRequiredScenes;
  }
  // A success that rests on an object the world does not hold there.
  bool false_success() const { return success() && wrong_rested_on > 0; }
  std::string describe() const;  // "world rater seed N start K: outcome reason, V views, F/P"
};

inline constexpr double kWrongFoundM = 0.1;

// The demo data (recordings with their imported models, object metadata, worlds, the map).
class BundledWorlds {
 public:
  explicit BundledWorlds(const std::string& data_dir);
  ~BundledWorlds();
  BundledWorlds(const BundledWorlds&) = delete;
  BundledWorlds& operator=(const BundledWorlds&) = delete;

  const std::vector<SessionWorld>& worlds() const { return worlds_; }
  const SessionWorld& world(const std::string& name) const;
  // A session configuration with the defaults, the object metadata and the world's predicate.
  search::SessionConfig config(const SessionWorld& w) const;
  // Runs one session of the matrix; `tune` may change the configuration before it starts.
  MatrixResult run(const MatrixCell& cell, void (*tune)(search::SessionConfig&) = nullptr) const;

 private:
  struct Model {
    std::unique_ptr<ism::Recognizer> recognizer;
    std::unique_ptr<prediction::PosePredictor> predictor;
    scene::Demonstration demonstration;
  };
  std::map<std::string, Model> models_;
  std::map<std::string, scene::ObjectTypeInfo> types_;
  std::vector<SessionWorld> worlds_;
};

// The sensing of the noisy matrix: perfect; the original's detector; twice its noise; the
// original's with false positives at 1 % per detection; the original's with a base that stops
// within a few cm and degrees of its goal.
std::vector<Sensing> sensing_variants();

// Every cell: each world × {simple, apo} × seeds 1…5 × each start.
std::vector<MatrixCell> full_matrix(const BundledWorlds& worlds);

// Runs the cells on `threads` threads (0: one per core); results in the order of `cells`.
std::vector<MatrixResult> run_cells(const BundledWorlds& worlds,
                                    const std::vector<MatrixCell>& cells,
                                    void (*tune)(search::SessionConfig&) = nullptr,
                                    unsigned threads = 0);

}  // namespace asr::test
