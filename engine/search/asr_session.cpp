#include "engine/search/asr_session.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "engine/common/error.hpp"
#include "engine/nbv/view_rating.hpp"
#include "engine/scene/object_type.hpp"

namespace asr::search {

using geometry::Pose;

const char* robot_failure_name(RobotFailure f) {
  return f == RobotFailure::Unavailable ? "robot_unavailable" : "robot_error";
}

const char* event_kind_name(EventKind k) {
  switch (k) {
    case EventKind::Transition:
      return "transition";
    case EventKind::Robot:
      return "robot";
    case EventKind::Detection:
      return "detection";
    case EventKind::Recognition:
      return "recognition";
    case EventKind::Prediction:
      return "prediction";
    case EventKind::View:
      return "view";
    case EventKind::Outcome:
      return "outcome";
  }
  return "?";
}

void apply_capabilities(SessionConfig& config, const RobotCapabilities& capabilities) {
  config.nbv.robot = capabilities.robot;
  config.nbv.frustum = capabilities.frustum;
  choose_confirmations(config.world_model, capabilities);
}

void choose_confirmations(WorldModelParameters& params, const RobotCapabilities& capabilities) {
  if (params.confirmations == 0)
    params.confirmations = capabilities.exact_detector ? 1 : kConfirmationsForErringDetectors;
}

void apply_object_types(SessionConfig& config,
                        const std::map<std::string, scene::ObjectTypeInfo>& types) {
  for (const auto& [type, info] : types) {
    if (info.lines_of_sight) config.lines_by_type[type] = *info.lines_of_sight;
    config.nbv.detection_seconds[type] = info.detection_seconds;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const auto& c : info.effective_bounding_box()) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    std::array<double, 3> half = {(hi.x() - lo.x()) / 2, (hi.y() - lo.y()) / 2,
                                  (hi.z() - lo.z()) / 2};
    std::sort(half.begin(), half.end());
    // The middle half extent (a flat plate fits lying down), at most the default box's: objects
    // are rarely seen with their widest side across the narrow vertical field of view.
    config.direct.margin_by_type[type] = std::min(half[1], scene::kDefaultBoxHalfExtentM);
    config.boxes_by_type[type] = scene::oriented_box(info.effective_bounding_box());
  }
}

AsrSession::AsrSession(std::vector<CategoryModel> models, SessionConfig config, RobotPort& robot)
    : models_(std::move(models)),
      config_(std::move(config)),
      robot_(robot),
      world_(config_.world_model) {
  std::sort(models_.begin(), models_.end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
}

void AsrSession::emit(EventKind kind, const std::string& message, EventDetails details) {
  SessionEvent e;
  e.id = static_cast<int>(events_.size()) + 1;
  e.kind = kind;
  e.from_state = state_name(state_);
  e.message = message;
  e.details = std::move(details);
  e.details.robot_seconds = stats_.robot_seconds;
  events_.push_back(std::move(e));
}

namespace {

// How far around a found object that was given up its type's places are searched again (the
// target lattice is 0.1 m, heights 0.15 m apart, and the object lies on furniture beside its
// detected centre: within 0.2 m a plate's place held 2 targets).
constexpr double kReopenRadiusM = 0.3;

// Why a planning call found no view, for an event's message.
std::string why_no_view(const nbv::NbvResult& r) {
  if (r.status == nbv::NbvStatus::UtilityBelowMinimum)
    return "best utility " + std::to_string(r.utility) + " below the minimum";
  return std::string(nbv::kNbvStatusNames.name(r.status));
}

}  // namespace

EventDetails AsrSession::view_details(const nbv::NbvResult& planned) const {
  EventDetails d;
  d.configuration = planned.configuration;
  d.view = planned.view;
  d.cameras = robot::camera_poses(config_.nbv.robot, planned.view);
  d.types = planned.object_types;
  return d;
}

void AsrSession::finish(Outcome o, const std::string& reason) {
  outcome_ = o;
  reason_ = reason;
  emit(EventKind::Outcome, std::string(outcome_name(o)) + (reason.empty() ? "" : ": " + reason));
}

void AsrSession::cancel(const std::string& reason) {
  if (state_ == State::Finished) return;
  suspended_ = false;
  finish(Outcome::Aborted, reason);
  state_ = State::Finished;
}

void AsrSession::suspend(const RobotError& e) {
  suspended_ = true;
  finish(Outcome::Aborted, std::string(robot_failure_name(e.failure())) + ": " + e.what());
}

bool AsrSession::resume() {
  if (!suspended_) return false;
  suspended_ = false;
  outcome_ = Outcome::None;
  reason_.clear();
  emit(EventKind::Robot, "resumed in " + std::string(state_name(state_)));
  return true;
}

bool AsrSession::limit_hit() {
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  if (stats_.views >= config_.limits.max_views) {
    finish(Outcome::LimitReached, "max_views");
  } else if (stats_.robot_seconds >= config_.limits.max_robot_seconds) {
    finish(Outcome::LimitReached, "max_robot_time");
  } else if (wall >= config_.limits.max_wall_seconds) {
    finish(Outcome::LimitReached, "max_wall_time");
  } else {
    return false;
  }
  return true;
}

State AsrSession::run_state() {
  switch (state_) {
    case State::ObjectSearchInit:
      return init();
    case State::InitialDetection:
      return initial_detection();
    case State::DirectSearch:
      return direct_search();
    case State::SceneRecognition:
      return scene_recognition();
    case State::ObjectPosePrediction:
      return object_pose_prediction();
    case State::NbvSetPointCloud:
      return nbv_set_point_cloud();
    case State::NextBestViewCalc:
      return next_best_view_calc();
    case State::MoveRobotToView:
      return move_robot_to_view();
    case State::ObjectDetection:
      return object_detection();
    case State::UpdatePosePredictions:
      return update_pose_predictions();
    case State::Finished:
      break;
  }
  return State::Finished;
}

bool AsrSession::step(std::stop_token stop) {
  interrupted_ = false;
  if (state_ == State::Finished || suspended_) return false;
  if (steps_ == 0) started_ = std::chrono::steady_clock::now();
  if (++steps_ > config_.limits.max_steps) {
    finish(Outcome::LimitReached, "max_steps");
    state_ = State::Finished;
    return false;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const State from = state_;
  State next = State::Finished;
  stop_ = stop;
  config_.recognition.stop = stop;
  config_.prediction.stop = stop;
  try {
    next = run_state();
  } catch (const RobotError& e) {
    // A state calls the robot before it changes anything, so on resume it runs again whole.
    suspend(e);
    return false;
  } catch (const Cancelled&) {
    // The computing states compute before they change what a rerun depends on.
    --steps_;
    interrupted_ = true;
    return false;
  }
  if (outcome_ != Outcome::None) next = State::Finished;
  stats_.compute_ms[state_name(from)] +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  SessionEvent e;
  e.id = static_cast<int>(events_.size()) + 1;
  e.kind = EventKind::Transition;
  e.from_state = state_name(from);
  e.to_state = state_name(next);
  e.message = e.from_state + " -> " + e.to_state;
  e.details.robot_seconds = stats_.robot_seconds;
  events_.push_back(std::move(e));
  state_ = next;
  return state_ != State::Finished;
}

std::vector<std::string> AsrSession::missing_types() const {
  std::set<std::string> t;
  for (const auto& [key, n] : world_.missing()) t.insert(key.type);
  return {t.begin(), t.end()};
}

std::vector<nbv::UsedView> AsrSession::used_views() const {
  std::vector<nbv::UsedView> out = filtered_views_;
  for (const auto& v : world_.viewports()) out.push_back({v.view, v.searched_types});
  return out;
}

nbv::NbvPrediction AsrSession::to_nbv(const std::string& type, const std::string& id,
                                      const Pose& pose, bool whole_box) const {
  auto it = config_.lines_by_type.find(type);
  const auto lines =
      it != config_.lines_by_type.end() ? it->second : scene::default_lines_of_sight();
  const auto box = config_.boxes_by_type.find(type);
  return nbv::make_prediction(
      type, id, pose, lines,
      whole_box && box != config_.boxes_by_type.end() ? &box->second : nullptr);
}

nbv::NbvPrediction AsrSession::to_nbv(const std::string& type, const std::string& id,
                                      const Pose& pose) const {
  return to_nbv(type, id, pose, config_.box_visibility);
}

bool AsrSession::should_see(const Pose& view, const std::string& type, const Pose& pose) const {
  return nbv::in_view(nbv::view_geometry(view, config_.nbv), to_nbv(type, "", pose, true),
                      config_.nbv);
}

bool AsrSession::surely_sees(const Pose& view, const std::string& type, const Pose& pose) const {
  return surely_sees(nbv::view_geometry(view, config_.nbv), view, to_nbv(type, "", pose, true));
}

bool AsrSession::surely_sees(const nbv::ViewGeometry& g, const Pose& view,
                             const nbv::NbvPrediction& p) const {
  const Eigen::Vector3d to_camera = view.position - p.position;
  const bool facing = std::any_of(p.lines.begin(), p.lines.end(), [&](const auto& line) {
    return geometry::angle_between(to_camera, line) < config_.nbv.normal_angle_rad;
  });
  return facing && nbv::in_view(g, p, config_.nbv, kSeenMarginM);
}

std::vector<nbv::NbvPrediction> AsrSession::whole_boxes(
    const std::vector<Unconfirmed>& open) const {
  std::vector<nbv::NbvPrediction> out;
  out.reserve(open.size());
  for (const auto& u : open) out.push_back(to_nbv(u.key.type, u.key.instance_id, u.pose, true));
  return out;
}

int AsrSession::surely_seen(const Pose& view, const std::vector<nbv::NbvPrediction>& boxes) const {
  const auto g = nbv::view_geometry(view, config_.nbv);
  return static_cast<int>(std::count_if(boxes.begin(), boxes.end(),
                                        [&](const auto& p) { return surely_sees(g, view, p); }));
}

std::optional<State> AsrSession::confirm_found() {
  if (config_.world_model.confirmations <= 1) return std::nullopt;
  world_.drop_redundant();
  if (confirm_stalls_ >= kConfirmStalls && set_aside_unconfirmed("looked at in vain"))
    return State::SceneRecognition;
  const auto open = world_.unconfirmed();
  if (open.empty()) return std::nullopt;
  cloud_.clear();
  for (const auto& u : open) cloud_.push_back(to_nbv(u.key.type, u.key.instance_id, u.pose));
  confirming_ = true;
  emit(EventKind::Prediction,
       std::to_string(open.size()) + " found objects to confirm before the success");
  return State::NextBestViewCalc;
}

int AsrSession::unconfirmed_seen(const Pose& view, const std::vector<Unconfirmed>& open) const {
  return surely_seen(view, whole_boxes(open));
}

bool AsrSession::looks_back_at(const robot::RobotConfiguration& from, const Pose& view,
                               const Unconfirmed& u) const {
  const auto& s = u.seen_from;
  const bool seen_there = s.x == from.x && s.y == from.y && s.theta == from.theta &&
                          s.pan == from.pan && s.tilt == from.tilt;
  return seen_there || surely_sees(view, u.key.type, u.pose);
}

std::optional<AsrSession::LookBack> AsrSession::best_look_back(
    const std::vector<Unconfirmed>& open) const {
  std::optional<LookBack> best;
  double best_distance = 0.0;
  const auto here = robot_.state().configuration;
  for (const auto& u : open) {
    if (u.looked_again) continue;
    const Pose view = robot::view_pose(config_.nbv.robot, u.seen_from);
    const int sees = static_cast<int>(std::count_if(open.begin(), open.end(), [&](const auto& o) {
      return looks_back_at(u.seen_from, view, o);
    }));
    const double distance = std::hypot(u.seen_from.x - here.x, u.seen_from.y - here.y);
    if (!best || sees > best->sees || (sees == best->sees && distance < best_distance)) {
      best = LookBack{u.seen_from, view, sees};
      best_distance = distance;
    }
  }
  return best;
}

std::optional<AsrSession::LookBack> AsrSession::best_group_view(
    const std::vector<Unconfirmed>& open) const {
  if (!config_.confirm_groups) return std::nullopt;
  // Bounded work: the groups come from the kMaxGroupObjects unconfirmed objects nearest the robot.
  const auto here = robot_.state().configuration;
  const auto boxes = whole_boxes(open);
  std::vector<Eigen::Vector3d> centres;
  for (const auto& p : boxes) centres.push_back(p.position + p.box_offset);
  std::vector<std::size_t> order(open.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const auto distance = [&](std::size_t i) {
    return std::hypot(centres[i].x() - here.x, centres[i].y() - here.y);
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return distance(a) < distance(b); });
  if (order.size() > kMaxGroupObjects) order.resize(kMaxGroupObjects);
  std::vector<Eigen::Vector3d> targets;
  Eigen::Vector3d all = Eigen::Vector3d::Zero();
  for (std::size_t i : order) all += centres[i] / static_cast<double>(order.size());
  if (!order.empty()) targets.push_back(all);
  for (std::size_t a = 0; a < order.size(); ++a) {
    for (std::size_t b = a + 1; b < order.size(); ++b)
      targets.push_back((centres[order[a]] + centres[order[b]]) / 2);
    targets.push_back(centres[order[a]]);
  }
  std::vector<robot::RobotConfiguration> bases{here};
  for (std::size_t i : order) bases.push_back(open[i].seen_from);
  std::optional<LookBack> best;
  double best_travel = 0.0;
  for (const auto& base : bases) {
    const double travel = std::hypot(base.x - here.x, base.y - here.y);
    // Only where the map lets the base stand: a robot may refuse a goal elsewhere, even one that
    // turns only the head where the base stopped (the simulator does).
    if (config_.cost_grid &&
        !config_.cost_grid->standable(base.x, base.y, config_.nbv.occupancy_threshold))
      continue;
    for (const auto& target : targets) {
      const auto aimed = robot::aim_head(config_.nbv.robot, base, target);
      if (!aimed) continue;
      const Pose view = robot::view_pose(config_.nbv.robot, *aimed);
      const int sees = surely_seen(view, boxes);
      if (sees > 0 &&
          (!best || sees > best->sees || (sees == best->sees && travel < best_travel))) {
        best = LookBack{*aimed, view, sees};
        best_travel = travel;
      }
    }
  }
  return best;
}

State AsrSession::look_back(const LookBack& back, const std::string& why) {
  return confirm_from(back, why + ": back to where " + std::to_string(back.sees) +
                                " unconfirmed objects were seen");
}

State AsrSession::aim_at_group(const LookBack& group, const std::string& why) {
  return confirm_from(group, why + ": the head aimed at a group, " + std::to_string(group.sees) +
                                 " unconfirmed objects in view");
}

State AsrSession::confirm_from(const LookBack& back, const std::string& message) {
  nbv::NbvResult res;
  for (const auto& u : world_.unconfirmed()) {
    if (!looks_back_at(back.from, back.view, u)) continue;
    world_.mark_looked_again(u);
    if (std::find(res.object_types.begin(), res.object_types.end(), u.key.type) ==
        res.object_types.end())
      res.object_types.push_back(u.key.type);
  }
  res.status = nbv::NbvStatus::Found;
  res.configuration = back.from;
  res.view = back.view;
  EventDetails d = view_details(res);
  emit(EventKind::View, message, std::move(d));
  planned_ = res;
  visiting_for_direct_ = false;
  return State::MoveRobotToView;
}

std::optional<State> AsrSession::confirm_elsewhere(const std::vector<Unconfirmed>& open,
                                                   int planned, const std::string& why) {
  const auto group = best_group_view(open);
  const auto back = best_look_back(open);
  if (group && group->sees > planned && (!back || group->sees >= back->sees))
    return aim_at_group(*group, why);
  if (back && back->sees > planned) return look_back(*back, why);
  return std::nullopt;
}

State AsrSession::look_again() {
  if (const auto next = confirm_elsewhere(world_.unconfirmed(), 0, "no view planned")) return *next;
  set_aside_unconfirmed("not seen again");
  return State::SceneRecognition;
}

bool AsrSession::set_aside_unconfirmed(const std::string& why) {
  confirm_stalls_ = 0;
  const std::size_t n = world_.suspend_unconfirmed();
  if (n > 0)
    emit(EventKind::Prediction, std::to_string(n) + " unconfirmed found objects set aside (" + why +
                                    "): searched again, one more detection there confirms them");
  return n > 0;
}

State AsrSession::init() {
  for (const auto& m : models_) {
    if (m.demonstration) world_.expect_from(*m.demonstration);
    scenes_[m.name] = SceneStatus{m.name, 0.0, false, false, std::nullopt};
  }
  const auto s = robot_.state();
  EventDetails d;
  d.configuration = s.configuration;
  d.view = s.view;
  d.frustum = config_.nbv.frustum;
  emit(EventKind::Robot,
       "robot at (" + std::to_string(s.configuration.x) + ", " + std::to_string(s.configuration.y) +
           ")",
       std::move(d));
  if (config_.mode == SearchMode::Direct || !config_.initial_detection) return State::DirectSearch;
  return State::InitialDetection;
}

bool AsrSession::detect_here(const std::vector<std::string>& searched) {
  const auto s = robot_.state();
  // Found objects not yet confirmed are searched again wherever a view sees them.
  std::vector<std::string> types = searched;
  if (config_.world_model.confirmations > 1) {
    for (const auto& u : world_.unconfirmed()) {
      if (std::find(types.begin(), types.end(), u.key.type) == types.end() &&
          should_see(s.view, u.key.type, u.pose))
        types.push_back(u.key.type);
    }
  }
  const DetectionResult d = robot_.detect(types);
  stats_.robot_seconds += d.seconds;
  ++stats_.views;
  Viewport vp{s.view, types, s.configuration, stats_.robot_seconds, {}};
  bool found_new = false;
  // The consumer's range check (§11.2): within 0.4 m of the optical axis and near the frustum.
  const Pose left_inv = robot::left_camera_pose(config_.nbv.robot, s.view).inverse();
  std::string message;
  EventDetails details;
  details.configuration = s.configuration;
  details.view = s.view;
  details.cameras = robot::camera_poses(config_.nbv.robot, s.view);
  details.types = types;
  world_.begin_view(reached_goal_.value_or(s.configuration));
  reached_goal_.reset();
  for (const auto& obj : d.objects) {
    const Eigen::Vector3d x = left_inv.transform_point(obj.pose.position);
    if (!(std::abs(x.y()) < 0.4 && std::abs(x.z()) < 0.4 &&
          x.x() > 0.9 * config_.nbv.frustum.ncp_m && x.x() < 1.1 * config_.nbv.frustum.fcp_m)) {
      continue;
    }
    scene::ObjectObservation o;
    o.type = obj.type;
    o.instance_id = obj.instance_id;
    o.pose = obj.pose;
    o.confidence = obj.confidence;
    if (world_.add_detection(o)) found_new = true;
    details.found.push_back(o);
    vp.found_types.push_back(obj.type);
    message += (message.empty() ? "" : ", ") + obj.type + ":" + obj.instance_id;
  }
  // Found objects confirmed, or dropped as missed where this view should have seen them.
  const bool changed = world_.end_view(types, [&](const std::string& type, const Pose& pose) {
    return surely_sees(s.view, type, pose);
  });
  if (confirming_) confirm_stalls_ = changed || found_new ? 0 : confirm_stalls_ + 1;
  found_new = found_new || changed;
  world_.record_viewport(std::move(vp));
  emit(EventKind::Detection,
       "searched " + std::to_string(types.size()) + " types, found [" + message + "]",
       std::move(details));
  return found_new;
}

State AsrSession::initial_detection() {
  if (limit_hit()) return State::Finished;
  if (detect_here(missing_types())) return State::SceneRecognition;
  if (config_.mode == SearchMode::Indirect) {
    finish(Outcome::Aborted, "no_initial_objects");
    return State::Finished;
  }
  return State::DirectSearch;
}

State AsrSession::scene_recognition() {
  const auto found = world_.found_objects();
  const auto missing = world_.missing();
  buffer_.clear();
  informed_before_weak_ = false;
  oracle_asked_ = false;
  std::string message;
  EventDetails details;
  for (const auto& m : models_) {
    auto& status = scenes_[m.name];
    status = SceneStatus{m.name, 0.0, false, false, std::nullopt};
    // all_found: every leaf key of the category is found.
    bool all = true;
    for (const auto& [key, n] : m.recognizer->tree().leaf_occurrences()) {
      if (world_.found_count(key) == 0) all = false;
    }
    status.all_found = all;
    if (!m.recognizer->is_relevant(found)) continue;
    ism::RecognitionCache* cache =
        config_.incremental_recognition ? &recognition_caches_[m.name] : nullptr;
    const std::size_t evaluated = cache ? cache->evaluated() : 0,
                      reused = cache ? cache->reused() : 0;
    const auto instances = m.recognizer->recognize(found, config_.recognition, nullptr, cache);
    stats_.isms_evaluated +=
        cache ? cache->evaluated() - evaluated : m.recognizer->tree().isms.size();
    stats_.isms_reused += cache ? cache->reused() - reused : 0;
    if (!instances.empty()) {
      status.best = instances.front();
      status.confidence = instances.front().confidence;
      status.instance_complete = instances.front().complete;
    }
    for (const auto& inst : instances) {
      if (used_instances_.count(inst.id)) continue;
      if (config_.drop_contradicted_instances && contradicted_by_found(inst, missing)) continue;
      std::vector<ism::MemberKey> still;
      for (const auto& k : inst.missing) {
        if (missing.count(k)) still.push_back(k);
      }
      if (still.empty()) continue;
      buffer_.push_back({inst.id, inst.category, inst.confidence, inst.reference_pose, still});
    }
    message += (message.empty() ? "" : ", ") + m.name + "=" + std::to_string(status.confidence);
  }
  for (const auto& [name, status] : scenes_) {
    details.confidences[name] = status.confidence;
    if (status.instance_complete) details.complete.push_back(name);
  }
  emit(EventKind::Recognition, message + "; buffer " + std::to_string(buffer_.size()),
       std::move(details));
  confirming_ = false;
  if (world_.all_found()) {
    if (const auto next = confirm_found()) return *next;
    finish(Outcome::FoundAllObjects, "");
    return State::Finished;
  }
  if (!config_.required_scenes.empty()) {
    const auto groups = required_scenes();
    if (std::all_of(groups.begin(), groups.end(), [](const auto& g) { return g.met; })) {
      if (const auto next = confirm_found()) return *next;
      finish(Outcome::FoundAllRequiredScenes, "");
      return State::Finished;
    }
  }
  if (config_.mode == SearchMode::Direct) return State::DirectSearch;
  return State::ObjectPosePrediction;
}

bool contradicted_by_found(const ism::SceneInstance& instance,
                           const std::map<ism::MemberKey, int>& still_missing) {
  for (const auto& key : instance.missing) {
    if (still_missing.count(key)) continue;  // not found yet: the instance may be right
    const bool matched_elsewhere =
        std::any_of(instance.objects.begin(), instance.objects.end(),
                    [&key](const ism::MatchedObject& o) { return o.key == key; });
    if (!matched_elsewhere) return true;
  }
  return false;
}

std::vector<RequiredSceneStatus> AsrSession::required_scenes() const {
  std::vector<RequiredSceneStatus> out;
  for (const auto& group : config_.required_scenes) {
    RequiredSceneStatus st{group, false, "", 0.0, false};
    for (const auto& c : group.categories) {
      auto it = scenes_.find(c);
      if (it == scenes_.end()) continue;
      const SceneStatus& sc = it->second;
      const bool met = sc.all_found && sc.confidence >= group.min_confidence;
      // A met category wins; otherwise the one with the higher confidence.
      const bool better = st.best_category.empty() || (met && !st.met) ||
                          (met == st.met && sc.confidence > st.best_confidence);
      if (better) st = {group, met, c, sc.confidence, sc.all_found};
    }
    out.push_back(std::move(st));
  }
  return out;
}

bool AsrSession::oracle_prediction() {
  oracle_asked_ = true;
  for (const auto& o : config_.oracle(world_.missing(), world_.found_objects()))
    cloud_.push_back(to_nbv(o.type, o.instance_id, o.pose));
  emit(EventKind::Prediction, std::to_string(cloud_.size()) + " poses from the oracle");
  return !cloud_.empty();
}

State AsrSession::object_pose_prediction() {
  cloud_.clear();
  if (config_.oracle && !oracle_asked_ && oracle_prediction()) return State::NbvSetPointCloud;
  if (config_.mode == SearchMode::Combined && !informed_exhausted_ && !buffer_.empty() &&
      std::all_of(buffer_.begin(), buffer_.end(), [this](const auto& b) {
        return b.confidence < config_.weak_instance_confidence;
      })) {
    informed_before_weak_ = true;  // the buffer stays for when the demonstrated poses are done
    return State::DirectSearch;
  }
  if (!buffer_.empty()) {
    std::map<std::string, prediction::CategoryModel> models;
    for (const auto& m : models_) {
      const int L = m.demonstration ? static_cast<int>(m.demonstration->snapshots.size()) : 1;
      models[m.name] = prediction::CategoryModel{m.predictor, std::max(1, L)};
    }
    prediction::PredictionParameters p = config_.prediction;
    p.seed = config_.seed + 7919 * (round_ + 1);
    const auto round = prediction::predict_round(buffer_, models, {}, p);
    ++round_;
    std::vector<prediction::BufferedInstance> rest;
    for (auto i : round.remaining) rest.push_back(buffer_[i]);
    for (const auto& [i, n] : round.drawn) used_instances_.insert(buffer_[i].id);
    buffer_ = std::move(rest);
    for (const auto& pr : round.predictions)
      cloud_.push_back(to_nbv(pr.type, pr.instance_id, pr.pose));
    emit(EventKind::Prediction, std::to_string(round.predictions.size()) + " predictions from " +
                                    std::to_string(round.drawn.size()) + " instances");
  }
  if (cloud_.empty()) {
    if (config_.mode == SearchMode::Indirect) {
      finish(Outcome::NoPredictionsLeft, "");
      return State::Finished;
    }
    return State::DirectSearch;
  }
  return State::NbvSetPointCloud;
}

State AsrSession::nbv_set_point_cloud() {
  // §6.2: earlier views count against the new cloud; mostly invalidated objects drop out.
  for (const auto& v : world_.viewports())
    nbv::invalidate(cloud_, v.view, v.searched_types, config_.nbv);
  const std::size_t before = cloud_.size();
  cloud_ = nbv::remove_invalidated(std::move(cloud_), config_.nbv.deactivated_ratio_remove);
  if (cloud_.empty()) return State::ObjectPosePrediction;
  EventDetails d;
  d.cloud = cloud_;
  emit(EventKind::Prediction,
       std::to_string(cloud_.size()) + " predictions for the planner, " +
           std::to_string(before - cloud_.size()) + " dropped as seen from earlier views",
       std::move(d));
  return State::NextBestViewCalc;
}

State AsrSession::next_best_view_calc() {
  nbv::NbvRequest req;
  req.predictions = cloud_;
  req.current = robot_.state().configuration;
  req.cost_grid = config_.cost_grid;
  req.parameters = config_.nbv;
  req.stop = stop_;
  nbv::NbvResult res = nbv::plan(req);
  if (!res.found()) {
    emit(EventKind::View, "no next best view: " + why_no_view(res));
    if (confirming_) return look_again();
    return State::ObjectPosePrediction;
  }
  if (confirming_) {
    // A confirmation goes where it sees the most unconfirmed objects: the planned view, the
    // head aimed at a group of them, or a place one of them was found from when that sees more.
    const auto open = world_.unconfirmed();
    const int planned = unconfirmed_seen(res.view, open);
    if (const auto next = confirm_elsewhere(open, planned, "the planned view sees fewer"))
      return *next;
  }
  // A confirmation searches the objects again where they were found.
  const auto remaining =
      confirming_ ? res.object_types : world_.not_yet_searched(res.view, res.object_types);
  EventDetails d = view_details(res);
  d.planned = res;
  d.planned->extra_ratings.clear();
  for (const auto& p : cloud_) {
    std::uint32_t mask = 0;
    for (std::size_t i = 0; i < p.active.size() && i < 32; ++i)
      mask |= (p.active[i] ? 1u : 0u) << i;
    d.active_lines.push_back(mask);
  }
  emit(EventKind::View, "planned view with utility " + std::to_string(res.utility), std::move(d));
  planned_ = res;
  visiting_for_direct_ = false;
  if (remaining.empty()) {
    reached_view_.reset();
    return State::UpdatePosePredictions;
  }
  planned_->object_types = remaining;
  return State::MoveRobotToView;
}

State AsrSession::move_robot_to_view() {
  if (limit_hit()) return State::Finished;
  const auto before = robot_.state().configuration;
  const MoveResult m = robot_.move_to(planned_->configuration);
  stats_.robot_seconds += m.seconds;
  stats_.distance_m += std::hypot(m.configuration.x - before.x, m.configuration.y - before.y);
  if (m.reached && config_.aim_head_after_move) aim_head_at_planned_view(m.configuration);
  reached_view_ = robot_.state().view;
  reached_goal_.reset();
  if (m.reached) reached_goal_ = planned_->configuration;
  if (!m.reached) {
    world_.record_viewport(Viewport{*reached_view_, {}, m.configuration, stats_.robot_seconds, {}});
    EventDetails d;
    d.configuration = m.configuration;
    emit(EventKind::View, "move failed: " + m.error, std::move(d));
    return visiting_for_direct_ ? State::DirectSearch : State::UpdatePosePredictions;
  }
  return State::ObjectDetection;
}

// A base that stopped off its goal (a navigation stack ends near it) turns the head so that the
// view axis points where the planned view's did (its view centre, at the IK's distance): a 2°
// heading error would otherwise shift the view by 3 cm per metre.
void AsrSession::aim_head_at_planned_view(const robot::RobotConfiguration& stands) {
  const auto& r = config_.nbv.robot;
  const geometry::Pose& planned = planned_->view;
  const Eigen::Vector3d target =
      planned.position + r.view_distance_m * (planned.orientation * Eigen::Vector3d::UnitX());
  const geometry::Pose now = robot::view_pose(r, stands);
  const double off =
      geometry::angle_between(now.orientation * Eigen::Vector3d::UnitX(), target - now.position);
  if (off < config_.aim_head_tolerance_rad) return;
  const auto aimed = robot::aim_head(r, stands, target);
  if (!aimed) return;
  const MoveResult h = robot_.move_to(*aimed);
  stats_.robot_seconds += h.seconds;
  EventDetails d;
  d.configuration = h.configuration;
  emit(EventKind::View,
       "the base stopped off its goal: the head turned " +
           std::to_string(off * 180 / geometry::kPi) + " deg to look where the planned view looked",
       std::move(d));
}

State AsrSession::object_detection() {
  if (limit_hit()) return State::Finished;
  if (detect_here(planned_->object_types)) return State::SceneRecognition;
  return visiting_for_direct_ ? State::DirectSearch : State::UpdatePosePredictions;
}

State AsrSession::update_pose_predictions() {
  int n = 0;
  if (reached_view_)
    n = nbv::invalidate(cloud_, *reached_view_, planned_->object_types, config_.nbv);
  if (n == 0) n = nbv::invalidate(cloud_, planned_->view, planned_->object_types, config_.nbv);
  return n > 0 ? State::NextBestViewCalc : State::ObjectPosePrediction;
}

State AsrSession::direct_search() {
  const auto missing = world_.missing();
  if (missing.empty()) return State::SceneRecognition;
  // §9.1 informed: the demonstrated poses of the missing objects as a pseudo cloud.
  if (!informed_exhausted_ && config_.mode != SearchMode::Direct) {
    std::vector<nbv::NbvPrediction> pseudo;
    for (const auto& m : models_) {
      if (!m.demonstration) continue;
      std::map<ism::MemberKey, std::vector<Pose>> poses;
      for (const auto& s : m.demonstration->snapshots) {
        for (const auto& o : s) {
          if (missing.count({o.type, o.instance_id}))
            poses[{o.type, o.instance_id}].push_back(o.pose);
        }
      }
      for (const auto& [key, list] : poses) {
        const std::size_t stride = std::max<std::size_t>(
            1, list.size() / static_cast<std::size_t>(config_.max_demo_poses));
        for (std::size_t i = 0; i < list.size(); i += stride)
          pseudo.push_back(to_nbv(key.type, key.instance_id, list[i]));
      }
    }
    if (!pseudo.empty()) {
      nbv::NbvRequest req;
      req.predictions = std::move(pseudo);
      req.current = robot_.state().configuration;
      req.cost_grid = config_.cost_grid;
      req.used_views = used_views();
      req.parameters = config_.nbv;
      req.stop = stop_;
      const nbv::NbvResult res = nbv::plan(req);
      if (!res.found()) {
        // The uninformed search comes next: its candidates are built now, before this step
        // changes anything (building them may stop the step).
        if (!informed_before_weak_) prepare_uninformed();
        emit(EventKind::View, "informed search: no view (" + why_no_view(res) + ", " +
                                  std::to_string(res.predictions_used) + " of " +
                                  std::to_string(req.predictions.size()) +
                                  " demonstrated poses left)");
      }
      if (res.found()) {
        const auto types = world_.not_yet_searched(res.view, res.object_types);
        // Types the viewport filter drops were searched from (almost) here: count this view
        // against them too, so that the planner moves on (§6.11).
        std::vector<std::string> dropped;
        for (const auto& t : res.object_types) {
          if (std::find(types.begin(), types.end(), t) == types.end()) dropped.push_back(t);
        }
        if (!dropped.empty()) filtered_views_.push_back({res.view, dropped});
        if (types.empty()) return State::DirectSearch;  // plan again with the view counted
        {
          planned_ = res;
          planned_->object_types = types;
          visiting_for_direct_ = true;
          emit(EventKind::View, "informed direct search view", view_details(*planned_));
          return State::MoveRobotToView;
        }
      }
    }
    if (!informed_before_weak_) prepare_uninformed();
    informed_exhausted_ = true;
    emit(EventKind::View, "informed direct search exhausted");
    if (informed_before_weak_) {
      informed_before_weak_ = false;
      return State::ObjectPosePrediction;  // now the weak instances' predictions
    }
  }
  // §9.2 uninformed: views covering the places objects can lie, most new coverage per second.
  while (auto v = next_uninformed_view()) {
    const auto config =
        robot::inverse_kinematics(config_.nbv.robot, v->view, robot_.state().configuration);
    if (!config) continue;
    nbv::NbvResult planned;
    planned.status = nbv::NbvStatus::Found;
    planned.view = v->view;
    planned.configuration = *config;
    planned.object_types = v->types;
    planned_ = planned;
    visiting_for_direct_ = true;
    emit(EventKind::View,
         "uninformed direct search view covering " + std::to_string(v->gain) +
             " unsearched (place, type) pairs; " + std::to_string(coverage_->views_left()) +
             " candidate views left",
         view_details(planned));
    return State::MoveRobotToView;
  }
  finish(Outcome::NowhereLeftToSearch, "");
  return State::Finished;
}

// The uninformed search's candidates, built once: a step that is stopped while they are built
// (a large map) has changed nothing yet and runs again whole.
void AsrSession::prepare_uninformed() {
  if (!coverage_) {
    std::set<std::string> types;
    double z_min = std::numeric_limits<double>::infinity();
    double z_max = -z_min;
    CoverageParameters direct = config_.direct;
    const bool places = direct.demonstrated_weight != 1.0;
    // Where the missing objects themselves were demonstrated; a type none of whose missing
    // objects was demonstrated falls back to where any object of it was.
    const auto missing = world_.missing();
    std::map<std::string, std::vector<Eigen::Vector3d>> of_missing, of_type;
    for (const auto& m : models_) {
      for (const auto& [key, n] : m.recognizer->tree().leaf_occurrences()) types.insert(key.type);
      if (!m.demonstration) continue;
      for (const auto& snapshot : m.demonstration->snapshots) {
        for (const auto& o : snapshot) {
          z_min = std::min(z_min, o.pose.position.z());
          z_max = std::max(z_max, o.pose.position.z());
          if (!places) continue;
          of_type[o.type].push_back(o.pose.position);
          if (direct.demonstrated_missing_objects && missing.count({o.type, o.instance_id}))
            of_missing[o.type].push_back(o.pose.position);
        }
      }
    }
    for (auto& [type, list] : of_type)
      direct.demonstrated_by_type[type] =
          of_missing.count(type) ? std::move(of_missing[type]) : std::move(list);
    for (const auto& [key, n] : world_.expected()) types.insert(key.type);
    if (direct.facing_by_lines) direct.facing_lines_by_type = demonstrated_facing_lines();
    coverage_.emplace(std::move(direct), config_.nbv, config_.cost_grid,
                      robot_.state().configuration,
                      std::vector<std::string>(types.begin(), types.end()), z_min, z_max, stop_);
    coverage_announced_ = false;
  }
}

// Each demonstrated type's lines of sight under the orientations it was demonstrated in (at
// most kFacingOrientations of them, evenly through the recordings): how it lies where it lies.
std::map<std::string, std::vector<std::vector<Eigen::Vector3d>>>
AsrSession::demonstrated_facing_lines() const {
  constexpr std::size_t kFacingOrientations = 8;
  std::map<std::string, std::vector<Eigen::Quaterniond>> orientations;
  for (const auto& m : models_) {
    if (!m.demonstration) continue;
    for (const auto& snapshot : m.demonstration->snapshots) {
      for (const auto& o : snapshot) orientations[o.type].push_back(o.pose.orientation);
    }
  }
  std::map<std::string, std::vector<std::vector<Eigen::Vector3d>>> out;
  for (const auto& [type, list] : orientations) {
    const auto it = config_.lines_by_type.find(type);
    const auto lines =
        it != config_.lines_by_type.end() ? it->second : scene::default_lines_of_sight();
    if (lines.empty()) continue;
    const std::size_t stride = std::max<std::size_t>(1, list.size() / kFacingOrientations);
    std::vector<Eigen::Quaterniond> sampled;
    for (std::size_t i = 0; i < list.size(); i += stride) sampled.push_back(list[i]);
    for (const auto& q : sampled) {
      std::vector<Eigen::Vector3d> world;
      for (const auto& l : lines) world.push_back(q * l);
      out[type].push_back(std::move(world));
    }
  }
  return out;
}

std::optional<CoverageView> AsrSession::next_uninformed_view() {
  prepare_uninformed();
  if (!coverage_announced_) {
    coverage_announced_ = true;
    emit(EventKind::View, "uninformed search: " + std::to_string(coverage_->view_count()) +
                              " candidate views from " +
                              std::to_string(coverage_->positions().size()) + " positions over " +
                              std::to_string(coverage_->target_count()) + " target points");
  }
  // Every viewport visited so far counts as searched for its types, and every place where a
  // found object was given up after them is searched again.
  const auto& vps = world_.viewports();
  const auto& released = world_.released();
  auto reopen_until = [&](std::size_t viewports) {
    for (; coverage_reopened_ < released.size() &&
           released[coverage_reopened_].after_viewports <= viewports;
         ++coverage_reopened_) {
      const auto& r = released[coverage_reopened_];
      coverage_->reopen(r.type, r.position, kReopenRadiusM);
      emit(EventKind::View, "uninformed search: the places around a " + r.type +
                                " given up are searched for it again");
    }
  };
  for (; coverage_recorded_ < vps.size(); ++coverage_recorded_) {
    reopen_until(coverage_recorded_);
    coverage_->record(vps[coverage_recorded_].view, vps[coverage_recorded_].searched_types);
  }
  reopen_until(vps.size());
  return coverage_->next(missing_types(), robot_.state().configuration);
}

}  // namespace asr::search
