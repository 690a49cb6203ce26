#include "server/service/session_types.hpp"

namespace asr::server {

SessionState capture_state(const search::AsrSession& session) {
  SessionState s;
  s.state = session.state();
  s.outcome = session.outcome();
  s.reason = session.reason();
  s.suspended = session.suspended();
  s.steps = session.steps();
  s.found = session.world_model().found_objects();
  for (const auto& [key, n] : session.world_model().missing())
    s.missing.push_back({key.type, key.instance_id, n});
  s.required = session.required_scenes();
  for (const auto& [category, status] : session.scenes()) {
    CategoryState& c = s.categories[category];
    c.confidence = status.confidence;
    c.all_found = status.all_found;
    c.instance_complete = status.instance_complete;
    if (status.best)
      c.best = BestInstance{status.best->id, status.best->confidence, status.best->reference_pose};
  }
  for (const auto& v : session.world_model().viewports())
    s.views.push_back({v.view, v.searched_types, v.found_types, v.robot_seconds});
  s.predictions = session.predictions();
  s.statistics = session.statistics();
  return s;
}

}  // namespace asr::server
