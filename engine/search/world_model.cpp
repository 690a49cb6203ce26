#include "engine/search/world_model.hpp"

#include <algorithm>
#include <set>

namespace asr::search {

void WorldModel::expect_from(const scene::Demonstration& demo) {
  for (const auto& snapshot : demo.snapshots) {
    std::map<ism::MemberKey, int> here;
    for (const auto& o : snapshot) ++here[ism::MemberKey{o.type, o.instance_id}];
    for (const auto& [key, n] : here) expected_[key] = std::max(expected_[key], n);
  }
}

bool WorldModel::add_detection(const scene::ObjectObservation& d) {
  const ism::MemberKey key{d.type, d.instance_id};
  auto& hyps = hypotheses_[key];
  const int before = found_count(key);
  Hypothesis* nearest = nullptr;
  double best = params_.instance_separation_m;
  const Eigen::Vector3d z = d.pose.orientation * Eigen::Vector3d::UnitZ();
  std::vector<Hypothesis*> contradicted;  // where the detection is, with another orientation
  for (auto& h : hyps) {
    const double dist = (h.pose.position - d.pose.position).norm();
    if (geometry::angle_between(h.pose.orientation * Eigen::Vector3d::UnitZ(), z) >
        params_.orientation_gate_rad) {
      if (dist <= params_.instance_separation_m) contradicted.push_back(&h);
      continue;
    }
    if (dist <= best) {
      best = dist;
      nearest = &h;
    }
  }
  if (nearest) {
    // Running mean: positions averaged, quaternions sign-aligned, averaged, normalised.
    const double n = nearest->count;
    Eigen::Quaterniond q = d.pose.orientation;
    if (q.coeffs().dot(nearest->pose.orientation.coeffs()) < 0) q.coeffs() *= -1.0;
    const Eigen::Vector3d p = (nearest->pose.position * n + d.pose.position) / (n + 1);
    Eigen::Quaterniond mean;
    mean.coeffs() = (nearest->pose.orientation.coeffs() * n + q.coeffs()) / (n + 1);
    nearest->pose = geometry::Pose(p, mean.normalized());
    ++nearest->count;
    nearest->touched = true;
    nearest->suspended = false;
    if (nearest->count == params_.confirmations) confirmed_in_view_ = true;
  } else {
    // A detection that agrees with none of the key's hypotheses contradicts them without
    // outweighing them: no miss of theirs in this view. Of an object expected once, all of them
    // (the detector saw it, elsewhere); of one expected more often, those where it lies with
    // another orientation (another instance may stand farther off). All stay until detections
    // that agree with one confirm it.
    const auto e = expected_.find(key);
    if (e == expected_.end() || e->second <= 1) {
      for (auto& h : hyps) h.touched = true;
    } else {
      for (Hypothesis* h : contradicted) h->touched = true;
    }
    // Bounded, whatever a detector reports: the hypothesis with the fewest detections (the
    // oldest of those) makes room.
    if (hyps.size() >= kMaxHypothesesPerKey) {
      const auto weakest = std::min_element(
          hyps.begin(), hyps.end(), [](const auto& a, const auto& b) { return a.count < b.count; });
      hyps.erase(weakest);
    }
    hyps.push_back(Hypothesis{d.pose, 1, 0, true, view_from_, false, false});
  }
  return found_count(key) > before;
}

void WorldModel::begin_view(const robot::RobotConfiguration& from) {
  confirmed_in_view_ = false;
  view_from_ = from;
  for (auto& [key, hyps] : hypotheses_) {
    for (auto& h : hyps) h.touched = false;
  }
}

bool WorldModel::end_view(
    const std::vector<std::string>& searched,
    const std::function<bool(const std::string& type, const geometry::Pose&)>& seen) {
  bool dropped = false;
  if (params_.confirmations > 1) {
    const std::set<std::string> types(searched.begin(), searched.end());
    for (auto& [key, hyps] : hypotheses_) {
      if (!types.count(key.type)) continue;
      for (auto& h : hyps) {
        if (!h.touched && !confirmed(h) && seen(key.type, h.pose)) ++h.misses;
      }
      const auto before = hyps.size();
      const auto given_up = [](const Hypothesis& h) { return h.misses >= h.count; };
      for (const auto& h : hyps) {
        if (given_up(h)) released_in_view_.push_back({key.type, h.pose.position, 0});
      }
      std::erase_if(hyps, given_up);
      dropped = dropped || hyps.size() != before;
    }
  }
  return dropped || confirmed_in_view_;
}

bool WorldModel::counts_as_found(const Hypothesis& h) const {
  return !h.suspended && h.count >= params_.min_count;
}

bool WorldModel::confirmed(const Hypothesis& h) const {
  return h.count >= params_.confirmations;
}

int WorldModel::confirmed_count(const std::vector<Hypothesis>& hyps) const {
  return static_cast<int>(std::count_if(hyps.begin(), hyps.end(),
                                        [this](const Hypothesis& h) { return confirmed(h); }));
}

std::vector<std::pair<ism::MemberKey, std::size_t>> WorldModel::unconfirmed_indices() const {
  std::vector<std::pair<ism::MemberKey, std::size_t>> out;
  for (const auto& [key, hyps] : hypotheses_) {
    const auto e = expected_.find(key);
    const int wanted = e == expected_.end() ? 1 : e->second;
    if (confirmed_count(hyps) >= wanted) continue;
    for (std::size_t i = 0; i < hyps.size(); ++i) {
      if (counts_as_found(hyps[i]) && !confirmed(hyps[i])) out.emplace_back(key, i);
    }
  }
  return out;
}

std::vector<Unconfirmed> WorldModel::unconfirmed() const {
  std::vector<Unconfirmed> out;
  for (const auto& [key, i] : unconfirmed_indices()) {
    const Hypothesis& h = hypotheses_.at(key)[i];
    out.push_back({key, h.pose, h.seen_from, h.looked_again});
  }
  return out;
}

void WorldModel::drop_redundant() {
  if (params_.confirmations <= 1) return;
  for (auto& [key, hyps] : hypotheses_) {
    const auto e = expected_.find(key);
    const int wanted = e == expected_.end() ? 1 : e->second;
    if (confirmed_count(hyps) < wanted) continue;
    std::erase_if(hyps, [this](const Hypothesis& h) { return !confirmed(h); });
  }
}

std::size_t WorldModel::suspend_unconfirmed() {
  const auto open = unconfirmed_indices();
  for (const auto& [key, i] : open) {
    Hypothesis& h = hypotheses_.at(key)[i];
    h.suspended = true;
    released_.push_back({key.type, h.pose.position, viewports_.size()});
    h.looked_again = false;  // found again later, it may be looked at again
  }
  return open.size();
}

void WorldModel::record_viewport(Viewport v) {
  viewports_.push_back(std::move(v));
  for (auto& r : released_in_view_) {
    r.after_viewports = viewports_.size();
    released_.push_back(std::move(r));
  }
  released_in_view_.clear();
}

void WorldModel::mark_looked_again(const Unconfirmed& u) {
  for (auto& h : hypotheses_[u.key]) {
    if ((h.pose.position - u.pose.position).norm() < 1e-9) h.looked_again = true;
  }
}

int WorldModel::found_count(const ism::MemberKey& key) const {
  auto it = hypotheses_.find(key);
  if (it == hypotheses_.end()) return 0;
  return static_cast<int>(
      std::count_if(it->second.begin(), it->second.end(),
                    [this](const Hypothesis& h) { return counts_as_found(h); }));
}

std::vector<scene::ObjectObservation> WorldModel::found_objects() const {
  std::vector<scene::ObjectObservation> out;
  for (const auto& [key, hyps] : hypotheses_) {
    for (const auto& h : hyps) {
      if (!counts_as_found(h)) continue;
      scene::ObjectObservation o;
      o.type = key.type;
      o.instance_id = key.instance_id;
      o.pose = h.pose;
      out.push_back(std::move(o));
    }
  }
  return out;
}

std::map<ism::MemberKey, int> WorldModel::missing() const {
  std::map<ism::MemberKey, int> out;
  for (const auto& [key, n] : expected_) {
    const int found = found_count(key);
    if (found < n) out[key] = n - found;
  }
  return out;
}

std::vector<std::string> WorldModel::not_yet_searched(const geometry::Pose& view,
                                                      const std::vector<std::string>& types) const {
  std::set<std::string> done;
  const Eigen::Vector3d axis = view.orientation * Eigen::Vector3d::UnitX();
  for (const auto& vp : viewports_) {
    if ((vp.view.position - view.position).norm() >= params_.viewport_filter_m) continue;
    if (geometry::angle_between(vp.view.orientation * Eigen::Vector3d::UnitX(), axis) >=
        params_.viewport_filter_rad) {
      continue;
    }
    done.insert(vp.searched_types.begin(), vp.searched_types.end());
  }
  std::vector<std::string> out;
  for (const auto& t : types) {
    if (!done.count(t)) out.push_back(t);
  }
  return out;
}

}  // namespace asr::search
