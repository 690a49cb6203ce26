#pragma once
// The ASR state machine (ALGORITHMS.md §10; seed §4.1): direct search until objects are found,
// then scene recognition → pose prediction → next-best-view → move → detect → invalidate, in a
// step-driven loop (one transition per step, each emitting an event) until all objects are
// found, the required scenes are, nothing is left, or a limit ends it.
#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "engine/common/enum_names.hpp"
#include "engine/ism/recognizer.hpp"
#include "engine/nbv/planner.hpp"
#include "engine/nbv/view_rating.hpp"
#include "engine/prediction/scene_sampler.hpp"
#include "engine/scene/object_type.hpp"
#include "engine/search/coverage_search.hpp"
#include "engine/search/robot_port.hpp"
#include "engine/search/world_model.hpp"

namespace asr::search {

enum class SearchMode { Combined, Indirect, Direct };

enum class State {
  ObjectSearchInit,
  InitialDetection,
  DirectSearch,
  SceneRecognition,
  ObjectPosePrediction,
  NbvSetPointCloud,
  NextBestViewCalc,
  MoveRobotToView,
  ObjectDetection,
  UpdatePosePredictions,
  Finished,
};
inline constexpr EnumNames<State, 11> kStateNames{{{
    {State::ObjectSearchInit, "OBJECT_SEARCH_INIT"},
    {State::InitialDetection, "INITIAL_DETECTION"},
    {State::DirectSearch, "DIRECT_SEARCH"},
    {State::SceneRecognition, "SCENE_RECOGNITION"},
    {State::ObjectPosePrediction, "OBJECT_POSE_PREDICTION"},
    {State::NbvSetPointCloud, "NBV_SET_POINT_CLOUD"},
    {State::NextBestViewCalc, "NEXT_BEST_VIEW_CALC"},
    {State::MoveRobotToView, "MOVE_ROBOT_TO_VIEW"},
    {State::ObjectDetection, "OBJECT_DETECTION"},
    {State::UpdatePosePredictions, "UPDATE_POSE_PREDICTIONS"},
    {State::Finished, "FINISHED"},
}}};
inline const char* state_name(State s) {
  return kStateNames.name(s).data();  // the names are literals: terminated
}

enum class Outcome {
  None,
  FoundAllObjects,
  FoundAllRequiredScenes,
  NoPredictionsLeft,
  NowhereLeftToSearch,
  LimitReached,
  Aborted,
};
inline constexpr EnumNames<Outcome, 7> kOutcomeNames{{{
    {Outcome::None, "none"},
    {Outcome::FoundAllObjects, "found_all_objects"},
    {Outcome::FoundAllRequiredScenes, "found_all_required_scenes"},
    {Outcome::NoPredictionsLeft, "no_predictions_left"},
    {Outcome::NowhereLeftToSearch, "nowhere_left_to_search"},
    {Outcome::LimitReached, "limit_reached"},
    {Outcome::Aborted, "aborted"},
}}};
inline const char* outcome_name(Outcome o) {
  return kOutcomeNames.name(o).data();
}

// A group is satisfied iff one of its categories is complete with confidence ≥ min (§10.3).
struct RequiredScene {
  std::vector<std::string> categories;
  double min_confidence = 0.0;
};

// How far a run is from one required group: the group's category closest to satisfying it.
struct RequiredSceneStatus {
  RequiredScene group;
  bool met = false;
  std::string best_category;     // "" before any recognition of the group's categories
  double best_confidence = 0.0;  // of best_category's best instance
  bool best_all_found = false;   // every object of best_category is found
};

struct SessionLimits {
  int max_views = 200;
  double max_robot_seconds = 7200.0;
  double max_wall_seconds = 1800.0;
  int max_steps = 100000;  // a safety net; every run terminates long before
};

struct CategoryModel {
  std::string name;
  const ism::Recognizer* recognizer = nullptr;
  const prediction::PosePredictor* predictor = nullptr;
  const scene::Demonstration* demonstration = nullptr;
};

struct SessionConfig {
  SearchMode mode = SearchMode::Combined;
  bool initial_detection = true;
  SessionLimits limits;
  std::vector<RequiredScene> required_scenes;
  std::uint64_t seed = 1;
  ism::RecognitionParameters recognition;
  prediction::PredictionParameters prediction;
  nbv::NbvParameters nbv;
  WorldModelParameters world_model;
  std::map<std::string, std::vector<Eigen::Vector3d>>
      lines_by_type;                                        // object frame; default lines otherwise
  std::map<std::string, scene::OrientedBox> boxes_by_type;  // object frame
  // Ours: a view counts a prediction as seen only if the object's whole box at the predicted pose
  // is in its frustum (nbv::NbvPrediction::box_half_axes). Off by default: measured in
  // bench_session_matrix, it helps the cupboard world and hurts story_1 (docs/PERFORMANCE.md).
  bool box_visibility = false;
  // Ours: when the base stops off its goal, the head turns to look where the planned view looked
  // (robot::aim_head; a head-only move) if the view axis is off by aim_head_tolerance_rad or more.
  bool aim_head_after_move = true;
  double aim_head_tolerance_rad = 0.5 * geometry::kPi / 180;
  // Ours: a confirmation may aim the head at a group of unconfirmed objects (all, a pair, one)
  // from where the base stands or stood when one of them was found, when that view sees more of
  // them than the planned view (AsrSession::best_group_view; docs/ALGORITHMS.md).
  bool confirm_groups = true;
  const scene::CostGrid* cost_grid = nullptr;
  CoverageParameters direct;  // uninformed search (§9.2)
  // Ours: partial instances contradicted by the found objects do not enter the buffer (see
  // contradicted_by_found). false keeps every partial instance, as the seed does.
  bool drop_contradicted_instances = true;
  // Ours: while every buffered instance is weaker than this confidence, the demonstrated poses
  // (informed direct search, §9.1) are searched before the instances' predictions; 0 = the seed's
  // order (indirect search whenever the buffer holds anything).
  double weak_instance_confidence = 0.25;
  int max_demo_poses = 200;  // informed search: demonstrated poses per key (§9.1)
  // Ours: scene recognition keeps each category's ISM results (ism::RecognitionCache) and only
  // evaluates again the ISMs the newly found objects reach; the same results, less work
  // (bench_sessions prints the time per recognition step with and without).
  bool incremental_recognition = true;
  // For benchmarks, not sessions: the poses of the keys still missing as an oracle knows them
  // (the world's placements not found yet), used before pose prediction once per recognition.
  // bench_session_matrix's oracle row: what the search costs with perfect recognition and
  // prediction, the planner's lower bound.
  std::function<std::vector<scene::ObjectObservation>(
      const std::map<ism::MemberKey, int>& missing,
      const std::vector<scene::ObjectObservation>& found)>
      oracle;
};

// Whether a partial instance leaves unmatched an object that the world model has found as often
// as it expects it (it is not in `still_missing`) without matching it anywhere else in its tree:
// the instance then puts that object where it is not, so its reference pose, from which the other
// missing objects would be predicted, is contradicted by what was seen.
bool contradicted_by_found(const ism::SceneInstance& instance,
                           const std::map<ism::MemberKey, int>& still_missing);

// Fills the per-type settings from object metadata: lines of sight, bounding box, detection time
// and the uninformed search's margin (the middle half extent of the bounding box).
void apply_object_types(SessionConfig& config,
                        const std::map<std::string, scene::ObjectTypeInfo>& types);

// Plans with the robot's kinematics and frustum (instead of MILD's defaults), and chooses the
// confirmations its detector needs if the configuration leaves them to the robot.
void apply_capabilities(SessionConfig& config, const RobotCapabilities& capabilities);
// WorldModelParameters::confirmations 0 → 1 for an exact detector, 2 for one that errs.
void choose_confirmations(WorldModelParameters& params, const RobotCapabilities& capabilities);

// What an event reports. Every step emits one Transition; the others say what the step did.
enum class EventKind {
  Transition,   // from_state -> to_state
  Robot,        // the robot's configuration at the start
  Detection,    // the types searched at a view and what was found
  Recognition,  // confidences per category and the size of the partial-instance buffer
  Prediction,   // a round of pose predictions
  View,         // a view planned, visited, or given up (NBV or direct search)
  Outcome,      // how the session ended
};
const char* event_kind_name(EventKind k);

// What an event shows besides its message, for viewers; empty where it does not apply.
struct EventDetails {
  double robot_seconds = 0.0;  // the session's robot time when the event happened
  std::optional<robot::RobotConfiguration> configuration;  // Robot, Detection, View
  std::optional<geometry::Pose> view;                      // Detection, View: the camera view
  std::vector<geometry::Pose> cameras;                     // the same: left and right camera
  std::vector<std::string> types;                          // searched (Detection), to search (View)
  std::vector<scene::ObjectObservation> found;             // Detection: the objects accepted there
  std::map<std::string, double> confidences;  // Recognition: best instance per category
  std::vector<std::string> complete;      // Recognition: categories whose best instance is complete
  std::vector<nbv::NbvPrediction> cloud;  // Prediction: what the planner gets
  // View (planned by NBV): per prediction of the last cloud, bit i set = line of sight i active.
  std::vector<std::uint32_t> active_lines;
  std::optional<nbv::NbvResult> planned;     // View (planned by NBV): utility, rating and costs
  std::optional<geometry::Frustum> frustum;  // Robot (at the start): the camera frustum
};

struct SessionEvent {
  int id = 0;
  EventKind kind = EventKind::Transition;
  std::string from_state;
  std::string to_state;
  std::string message;
  EventDetails details;
};

struct SessionStatistics {
  int views = 0;
  double robot_seconds = 0.0;
  double distance_m = 0.0;
  std::map<std::string, double> compute_ms;  // per state
  // ISM evaluations in scene recognition, and those taken over from earlier steps.
  std::size_t isms_evaluated = 0;
  std::size_t isms_reused = 0;
};

struct SceneStatus {
  std::string category;
  double confidence = 0.0;
  bool all_found = false;
  bool instance_complete = false;
  std::optional<ism::SceneInstance> best;
};

class AsrSession {
 public:
  AsrSession(std::vector<CategoryModel> models, SessionConfig config, RobotPort& robot);

  // One transition. Returns false once the session has finished.
  // A requested `stop` ends a computing state (recognition, prediction, planning) early: the step
  // then does not happen — nothing changes, interrupted() says so, step() returns false — and
  // runs again whole on the next call.
  bool step(std::stop_token stop = {});
  void cancel(const std::string& reason = "cancelled");
  // After a robot call failed (RobotError) the session is suspended: outcome Aborted with the
  // failure as reason, the failed state not left. resume() clears that so that step() tries the
  // state again; false if the session was not suspended.
  bool resume();
  bool suspended() const { return suspended_; }
  bool interrupted() const { return interrupted_; }

  State state() const { return state_; }
  Outcome outcome() const { return outcome_; }
  const std::string& reason() const { return reason_; }
  const std::vector<SessionEvent>& events() const { return events_; }
  const WorldModel& world_model() const { return world_; }
  const std::map<std::string, SceneStatus>& scenes() const { return scenes_; }
  const SessionStatistics& statistics() const { return stats_; }
  std::size_t predictions() const { return cloud_.size(); }
  // Each required group with whether it is met and, if not, by how much it is missed.
  std::vector<RequiredSceneStatus> required_scenes() const;
  int steps() const { return steps_; }

 private:
  State init();
  State initial_detection();
  State direct_search();
  State scene_recognition();
  State object_pose_prediction();
  State nbv_set_point_cloud();
  State next_best_view_calc();
  State move_robot_to_view();
  void aim_head_at_planned_view(const robot::RobotConfiguration& stands);
  State object_detection();
  State update_pose_predictions();

  State run_state();  // the current state's work; returns the next state
  void finish(Outcome o, const std::string& reason);
  void suspend(const RobotError& e);
  void emit(EventKind kind, const std::string& message, EventDetails details = {});
  EventDetails view_details(const nbv::NbvResult& planned) const;  // a View event's details
  bool limit_hit();
  std::vector<std::string> missing_types() const;
  // Detects `types` at the current pose, records the viewport, merges; true if a key became found.
  bool detect_here(const std::vector<std::string>& types);
  std::vector<nbv::UsedView> used_views() const;
  nbv::NbvPrediction to_nbv(const std::string& type, const std::string& id,
                            const geometry::Pose& pose) const;
  // The same with the type's box whatever box_visibility says (`whole_box`) or without it.
  nbv::NbvPrediction to_nbv(const std::string& type, const std::string& id,
                            const geometry::Pose& pose, bool whole_box) const;
  void prepare_uninformed();
  // Whether the objects a success would rest on need another look (then the cloud holds them).
  // Before a success: the state that confirms the found objects it would rest on (a view of
  // them, or a recognition without those dropped), or none when they are confirmed.
  std::optional<State> confirm_found();
  // With no view planned to confirm them: back to where an unconfirmed object was first seen, or,
  // once each was looked at from there, the unconfirmed ones set aside.
  State look_again();
  // A place an unconfirmed object was first seen from, its view, and how many unconfirmed
  // objects that view should see.
  struct LookBack {
    robot::RobotConfiguration from;
    geometry::Pose view;
    int sees = 0;
  };
  // Of the places the unconfirmed objects not yet looked back at were first seen from, the one
  // whose view sees the most of them (the nearest of those); none when each was looked back at.
  std::optional<LookBack> best_look_back(const std::vector<Unconfirmed>& open) const;
  // The view that should see the most unconfirmed objects with the head aimed at a group of
  // them (all, each pair, each one) from where the base stands or stood when one was found (the
  // base that moves least among those that see as many); none when no such view sees any.
  std::optional<LookBack> best_group_view(const std::vector<Unconfirmed>& open) const;
  // Moves there to detect again; the objects its view should see count as looked back at.
  State look_back(const LookBack& back, const std::string& why);
  State aim_at_group(const LookBack& group, const std::string& why);
  State confirm_from(const LookBack& view, const std::string& message);  // both of them
  // The group view or the look back, whichever sees more, when it sees more than `planned`
  // unconfirmed objects (the group view on a tie); none when neither does.
  std::optional<State> confirm_elsewhere(const std::vector<Unconfirmed>& open, int planned,
                                         const std::string& why);
  static constexpr std::size_t kMaxGroupObjects = 12;
  // Whether looking back from `from` (whose view is `view`) looks at `u`: it was first seen
  // there, or the view should see it.
  bool looks_back_at(const robot::RobotConfiguration& from, const geometry::Pose& view,
                     const Unconfirmed& u) const;
  // How many of `open` the view surely sees (surely_sees).
  int unconfirmed_seen(const geometry::Pose& view, const std::vector<Unconfirmed>& open) const;
  // Sets the unconfirmed found objects aside (WorldModel::suspend_unconfirmed: their keys are
  // missing again, one more detection confirms them); whether there were any.
  bool set_aside_unconfirmed(const std::string& why);
  bool oracle_prediction();  // the cloud from SessionConfig::oracle; whether it holds any
  // Whether the view `view` should have seen an object of `type` at `pose` (its whole box): the
  // unconfirmed objects a detection searches for besides its own types.
  bool should_see(const geometry::Pose& view, const std::string& type,
                  const geometry::Pose& pose) const;
  // The same with the box kSeenMarginM inside the frustum and a line of sight within the normal
  // angle: robust to the pose noise of the estimate and to a detector that needs the object to
  // face it. What confirmations count, and what a miss needs.
  bool surely_sees(const geometry::Pose& view, const std::string& type,
                   const geometry::Pose& pose) const;
  bool surely_sees(const nbv::ViewGeometry& g, const geometry::Pose& view,
                   const nbv::NbvPrediction& whole_box) const;
  // The unconfirmed objects as predictions with their whole boxes, and how many of those a view
  // surely sees (the view's geometry built once).
  std::vector<nbv::NbvPrediction> whole_boxes(const std::vector<Unconfirmed>& open) const;
  int surely_seen(const geometry::Pose& view, const std::vector<nbv::NbvPrediction>& boxes) const;
  static constexpr double kSeenMarginM = 0.03;
  std::optional<CoverageView> next_uninformed_view();
  std::map<std::string, std::vector<std::vector<Eigen::Vector3d>>> demonstrated_facing_lines()
      const;

  std::vector<CategoryModel> models_;
  SessionConfig config_;
  RobotPort& robot_;
  State state_ = State::ObjectSearchInit;
  Outcome outcome_ = Outcome::None;
  std::string reason_;
  std::vector<SessionEvent> events_;
  WorldModel world_;
  std::map<std::string, SceneStatus> scenes_;
  std::map<std::string, ism::RecognitionCache> recognition_caches_;  // per category
  SessionStatistics stats_;
  int steps_ = 0;
  bool suspended_ = false;
  bool interrupted_ = false;
  std::stop_token stop_;  // of the step in progress
  std::chrono::steady_clock::time_point started_;

  std::vector<prediction::BufferedInstance> buffer_;
  std::set<std::string> used_instances_;
  std::uint64_t round_ = 0;
  std::vector<nbv::NbvPrediction> cloud_;
  std::optional<nbv::NbvResult> planned_;  // the view being visited
  bool visiting_for_direct_ = false;
  // Confirming the found objects before a success (WorldModelParameters::confirmations): the
  // cloud holds them, views that change nothing count, and after kConfirmStalls of those (or
  // with no view left to plan, after looking again from where each was seen) the unconfirmed
  // ones are set aside: a success never rests on them.
  static constexpr int kConfirmStalls = 3;
  bool confirming_ = false;
  int confirm_stalls_ = 0;
  std::optional<geometry::Pose> reached_view_;
  // The goal of the move that reached the view being detected in (a standable configuration;
  // where the robot stopped may not be, when it stops off its goal): what a found object is
  // looked back at from.
  std::optional<robot::RobotConfiguration> reached_goal_;
  bool informed_exhausted_ = false;
  bool oracle_asked_ = false;                  // SessionConfig::oracle, since the last recognition
  bool informed_before_weak_ = false;          // direct search is visiting before weak instances
  std::vector<nbv::UsedView> filtered_views_;  // planned views whose types the filter dropped
  std::optional<CoverageSearch> coverage_;     // built on first use
  bool coverage_announced_ = false;            // its event emitted
  std::size_t coverage_recorded_ = 0;          // viewports already counted in it
  std::size_t coverage_reopened_ = 0;          // world_.released() applied to coverage_
};

}  // namespace asr::search
