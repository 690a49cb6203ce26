#include "engine/ism/recognizer.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string_view>
#include <tuple>
#include <unordered_map>

#include "engine/common/check.hpp"
#include "engine/geometry/kernel.hpp"

namespace asr::ism {

namespace {

using geometry::Pose;

constexpr double kEarlyStopConfidence = 1.0 - 1e-6;  // ism.early_stop_confidence
constexpr double kImprovementEps = 1e-12;  // an origin replaces the best only if better by more
constexpr double kBoxSlackM2 = 1e-12;      // m², far above the rounding of a squared distance
constexpr double kThresholdMargin = 1e-9;  // of a confidence bound against min_confidence

struct CompiledVote {
  double radius;
  Eigen::Quaterniond o2r_dir;
  Eigen::Quaterniond o2r_rot;
  Eigen::Quaterniond r2o_rot;
  Eigen::Vector3d o2r_dir_x;  // R(o2r_dir)·e_x
  Eigen::Vector3d r2o_dir_x;  // R(r2o_dir)·e_x
  Eigen::Vector3d r2o_rot_x;  // R(r2o_rot)·e_x
  Eigen::Vector3d r2o_rot_y;  // R(r2o_rot)·e_y
  int snapshot_index;
};

struct CompiledMember {
  MemberKey key;
  int child = -1;  // index of the child ISM for a virtual member
  std::vector<CompiledVote> votes;
  std::vector<int> by_snapshot;  // vote indices by (snapshot index, index): the origin order
};

struct CompiledIsm {
  std::string name;
  double expected_max_weight = 1.0;
  std::vector<CompiledMember> members;  // sorted by key
  std::unordered_map<std::string, std::vector<int>> members_by_type;
  int parent = -1;
  int height = 0;
  std::map<MemberKey, int> leaf_occurrences;  // over the subtree rooted here
};

// One object the ISMs see: a real observation or the result of a child ISM.
struct Input {
  std::string type;
  std::string id;
  Pose pose;
  Eigen::Matrix3d rotation;                                 // R(q)
  Eigen::Vector3d x_axis;                                   // R(q)·e_x
  Eigen::Vector3d symmetry_axis = Eigen::Vector3d::Zero();  // R(q)·e_y if rotation-invariant
  double weight = 1.0;
  double confidence = 1.0;
  int real_index = -1;  // index in the caller's observations, -1 for virtual objects
  int ism = -1;         // virtual: the ISM and result it stands for
  int result = -1;
};

struct VotedPose {
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
  int member;
  int source;
  int vote;
  int snapshot;  // of the vote, for the origin order
  double weight;
  // A copy of a rotation-invariant source's vote turned about the source's symmetry axis: it
  // only finds the source as a supporter of nearby origins and is never an origin itself.
  bool ring = false;
};

struct Support {
  int member;
  int source;
  double score;
};

struct IsmResult {
  Pose reference;
  double confidence = 0.0;
  double weight = 0.0;
  int origin_member = -1;
  int origin_source = -1;
  int origin_snapshot = -1;
  int origin_vote = -1;
  double origin_weight = 0.0;
  std::vector<Support> supports;
};

struct BinKey {
  long long x, y, z;
  bool operator==(const BinKey&) const = default;
  auto operator<=>(const BinKey&) const = default;
};
struct BinKeyHash {
  std::size_t operator()(const BinKey& k) const {
    std::size_t h = static_cast<std::size_t>(k.x) * 73856093u;
    h ^= static_cast<std::size_t>(k.y) * 19349663u;
    h ^= static_cast<std::size_t>(k.z) * 83492791u;
    return h;
  }
};

// ⌊x/b + ½⌋, snapped to the nearest integer within 1e-6 (as the original discretizes).
long long bin_index(double x, double b) {
  const double t = x / b + 0.5;
  const double r = std::round(t);
  if (std::abs(t - r) < 1e-6) return static_cast<long long>(r);
  return static_cast<long long>(std::floor(t));
}

// Bin keys to bin numbers: open addressing with linear probing, grown at half load (one array,
// no node per bin).
class BinIndex {
 public:
  // The number of `key`; `next` and true if it had none.
  std::pair<int, bool> insert(const BinKey& key, int next) {
    if (2 * (used_ + 1) > slots_.size()) grow();
    for (std::size_t i = home(key);; i = (i + 1) & (slots_.size() - 1)) {
      Slot& slot = slots_[i];
      if (slot.bin < 0) {
        slot = Slot{key, next};
        ++used_;
        return {next, true};
      }
      if (slot.key == key) return {slot.bin, false};
    }
  }
  // The number of `key`, −1 if none.
  int find(const BinKey& key) const {
    if (slots_.empty()) return -1;
    for (std::size_t i = home(key);; i = (i + 1) & (slots_.size() - 1)) {
      const Slot& slot = slots_[i];
      if (slot.bin < 0) return -1;
      if (slot.key == key) return slot.bin;
    }
  }

 private:
  struct Slot {
    BinKey key{0, 0, 0};
    int bin = -1;
  };
  std::size_t home(const BinKey& key) const {
    return static_cast<std::size_t>((BinKeyHash{}(key)*0x9E3779B97F4A7C15ull) >> shift_);
  }
  void grow() {
    std::vector<Slot> old = std::move(slots_);
    const std::size_t size = std::max<std::size_t>(64, 2 * old.size());
    slots_.assign(size, Slot{});
    shift_ = 64 - std::countr_zero(size);
    used_ = 0;
    for (const Slot& slot : old) {
      if (slot.bin >= 0) insert(slot.key, slot.bin);
    }
  }
  std::vector<Slot> slots_;
  std::size_t used_ = 0;
  int shift_ = 64;
};

bool pose_equal(const Pose& a, const Pose& b) {
  return a.is_approx(b, geometry::kPoseEpsM, geometry::kPoseEpsRad);
}

}  // namespace

namespace {
// v in units of 0.1 mm (or 1e-4 of a quaternion component), in decimal, appended to s.
void append_rounded(std::string& s, double v) {
  char digits[24];
  const auto end = std::to_chars(digits, digits + sizeof digits, std::llround(v * 1e4)).ptr;
  s.append(digits, end);
}
}  // namespace

std::string instance_value_id(const SceneInstance& inst) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  auto mix = [&](std::string_view s) {
    for (unsigned char c : s) {
      h ^= c;
      h *= 1099511628211ull;
    }
    h ^= 0xff;
    h *= 1099511628211ull;
  };
  std::string number;
  auto mix_rounded = [&](double v) {
    number.clear();
    append_rounded(number, v);
    mix(number);
  };
  auto mix_pose = [&](const Pose& p) {
    const Eigen::Quaterniond q = geometry::canonical(p.orientation);
    for (int k = 0; k < 3; ++k) mix_rounded(p.position[k]);
    mix_rounded(q.w());
    mix_rounded(q.x());
    mix_rounded(q.y());
    mix_rounded(q.z());
  };
  mix(inst.category);
  mix_pose(inst.reference_pose);
  std::vector<std::string> leaves;
  leaves.reserve(inst.objects.size());
  for (const auto& o : inst.objects) {
    std::string s;
    s.reserve(o.key.type.size() + o.key.instance_id.size() + 64);
    s.append(o.key.type).append("\x1f").append(o.key.instance_id);
    const Eigen::Quaterniond q = geometry::canonical(o.pose.orientation);
    for (int k = 0; k < 3; ++k) append_rounded(s.append(","), o.pose.position[k]);
    for (double c : {q.w(), q.x(), q.y(), q.z()}) append_rounded(s.append(","), c);
    leaves.push_back(std::move(s));
  }
  std::sort(leaves.begin(), leaves.end());
  for (const auto& l : leaves) mix(l);
  static const char* hex = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i) {
    out[static_cast<std::size_t>(i)] = hex[h & 15];
    h >>= 4;
  }
  return out;
}

void RecognitionParameters::validate() const {
  ASR_REQUIRE(std::isfinite(bin_size_m) && bin_size_m >= kMinBinSizeM && bin_size_m <= kMaxBinSizeM,
              "/bin_size", "must be in [0.01, 10] metres");
  ASR_REQUIRE(max_results > 0 && max_votes > 0, "/max_results", "must be > 0");
  ASR_REQUIRE(std::isfinite(max_projection_angle_deg) && max_projection_angle_deg > 0.0 &&
                  max_projection_angle_deg <= 180.0,
              "/max_projection_angle_deg", "must be in (0, 180]");
  ASR_REQUIRE(max_results_per_category >= 0, "/max_results_per_category", "must be ≥ 0");
  ASR_REQUIRE(std::isfinite(min_confidence) && min_confidence >= 0.0 && min_confidence <= 1.0,
              "/min_confidence", "must be in [0, 1]");
  ASR_REQUIRE(std::is_sorted(rotation_invariant_types.begin(), rotation_invariant_types.end()),
              "/rotation_invariant_types", "must be sorted");
}

// What a cache keeps per ISM: the inputs it voted with last time and what it found then (with
// sources numbered within those inputs).
struct RecognitionCache::Impl {
  struct Entry {
    bool valid = false;
    std::vector<Input> inputs;
    std::vector<IsmResult> results;
  };
  const void* owner = nullptr;  // the recognizer the entries belong to
  double bin_size_m = 0.0, max_projection_angle_deg = 0.0;
  double min_confidence = 0.0;  // the root ISM's results depend on it (its threshold bound)
  Rater rater = Rater::Apo;
  bool exhaustive = false;
  TieBreak tie_break = TieBreak::First;
  std::vector<Entry> entries;                        // per ISM, in evaluation order
  std::atomic<std::size_t> reused{0}, evaluated{0};  // ISMs of one height run side by side

  // Forgets everything if the recognizer or the parameters that shape an evaluation changed.
  void prepare(const void* recognizer, std::size_t isms, const RecognitionParameters& p) {
    const bool same = owner == recognizer && bin_size_m == p.bin_size_m &&
                      max_projection_angle_deg == p.max_projection_angle_deg &&
                      min_confidence == p.min_confidence && rater == p.rater &&
                      exhaustive == p.exhaustive && tie_break == p.tie_break &&
                      entries.size() == isms;
    if (same) return;
    owner = recognizer;
    bin_size_m = p.bin_size_m;
    max_projection_angle_deg = p.max_projection_angle_deg;
    min_confidence = p.min_confidence;
    rater = p.rater;
    exhaustive = p.exhaustive;
    tie_break = p.tie_break;
    entries.assign(isms, Entry{});
  }
};

RecognitionCache::RecognitionCache() : impl_(std::make_unique<Impl>()) {}
RecognitionCache::~RecognitionCache() = default;
RecognitionCache::RecognitionCache(RecognitionCache&&) noexcept = default;
RecognitionCache& RecognitionCache::operator=(RecognitionCache&&) noexcept = default;
std::size_t RecognitionCache::reused() const {
  return impl_->reused;
}
std::size_t RecognitionCache::evaluated() const {
  return impl_->evaluated;
}

namespace {
// Two inputs an ISM cannot tell apart (the caller's index aside).
bool same_input(const Input& a, const Input& b) {
  return a.type == b.type && a.id == b.id && a.pose.position == b.pose.position &&
         a.pose.orientation.coeffs() == b.pose.orientation.coeffs() &&
         a.symmetry_axis == b.symmetry_axis && a.weight == b.weight &&
         a.confidence == b.confidence && a.ism == b.ism && a.result == b.result;
}
}  // namespace

struct Recognizer::Impl {
  IsmTree tree;
  Compatibility compat;
  std::vector<CompiledIsm> isms;  // evaluation order: ascending height, then name
  int root = -1;

  Impl(IsmTree t, Compatibility c) : tree(std::move(t)), compat(c) {
    validate_tree(tree);
    std::vector<std::string> names;
    for (const auto& [name, m] : tree.isms) names.push_back(name);
    std::stable_sort(names.begin(), names.end(), [&](const std::string& a, const std::string& b) {
      return tree.height(a) < tree.height(b);
    });
    std::map<std::string, int> index;
    for (std::size_t i = 0; i < names.size(); ++i) index[names[i]] = static_cast<int>(i);
    isms.resize(names.size());
    for (std::size_t i = 0; i < names.size(); ++i) {
      const Ism& src = tree.isms.at(names[i]);
      CompiledIsm& m = isms[i];
      m.name = src.name;
      m.expected_max_weight = static_cast<double>(src.expected_max_weight);
      m.height = tree.height(src.name);
      for (const auto& [key, votes] : src.votes) {
        CompiledMember cm;
        cm.key = key;
        if (tree.is_virtual(key)) cm.child = index.at(key.type);
        for (const auto& v : votes) {
          CompiledVote cv;
          cv.radius = v.radius;
          cv.o2r_dir = v.o2r_dir;
          cv.o2r_rot = v.o2r_rot;
          cv.r2o_rot = v.r2o_rot;
          cv.o2r_dir_x = v.o2r_dir * Eigen::Vector3d::UnitX();
          cv.r2o_dir_x = v.r2o_dir * Eigen::Vector3d::UnitX();
          cv.r2o_rot_x = v.r2o_rot * Eigen::Vector3d::UnitX();
          cv.r2o_rot_y = v.r2o_rot * Eigen::Vector3d::UnitY();
          cv.snapshot_index = v.snapshot_index;
          cm.votes.push_back(cv);
        }
        cm.by_snapshot.resize(cm.votes.size());
        for (std::size_t v = 0; v < cm.votes.size(); ++v) cm.by_snapshot[v] = static_cast<int>(v);
        std::stable_sort(cm.by_snapshot.begin(), cm.by_snapshot.end(), [&](int a, int c) {
          return cm.votes[a].snapshot_index < cm.votes[c].snapshot_index;
        });
        m.members.push_back(std::move(cm));
      }
      for (std::size_t k = 0; k < m.members.size(); ++k) {
        m.members_by_type[m.members[k].key.type].push_back(static_cast<int>(k));
        if (m.members[k].child >= 0) isms[m.members[k].child].parent = static_cast<int>(i);
      }
    }
    root = index.at(tree.root);
    // Leaf occurrences per subtree (children come first in evaluation order).
    for (auto& m : isms) {
      for (const auto& mem : m.members) {
        if (mem.child < 0) {
          ++m.leaf_occurrences[mem.key];
        } else {
          for (const auto& [k, n] : isms[mem.child].leaf_occurrences) m.leaf_occurrences[k] += n;
        }
      }
    }
  }

  std::vector<IsmResult> evaluate(const CompiledIsm& m, const std::vector<Input>& inputs,
                                  const RecognitionParameters& params,
                                  RecognitionStats& stats) const;
  // ISM i over the inputs it votes with (those of its member types, in input order; the others
  // cannot change its results), taken from the cache if they equal last time's. Sources in the
  // results are indices into `inputs`.
  std::vector<IsmResult> evaluate_voters(std::size_t i, const std::vector<Input>& inputs,
                                         const RecognitionParameters& params,
                                         RecognitionStats& stats,
                                         RecognitionCache::Impl* cache) const;
  // The instance of result `result` of ISM `ism`; its sub-instances are built once per
  // recognition (`built`, per ISM and result) however many instances hold them.
  using BuiltInstances = std::vector<std::vector<std::optional<SceneInstance>>>;
  SceneInstance build_instance(int ism, int result,
                               const std::vector<std::vector<IsmResult>>& results,
                               const std::vector<Input>& inputs,
                               const std::vector<scene::ObjectObservation>& observations,
                               BuiltInstances& built) const;
};

// The copies of a rotation-invariant source's voted pose for the other twists about its symmetry
// axis, spaced so that neighbouring copies lie at most ρ/2 apart: one of them lands within the
// neighbourhood of the origin the source's true twist points to.
void add_ring(const Input& in, const CompiledVote& cv, const VotedPose& vp, double rho2,
              std::vector<VotedPose>& out) {
  const Eigen::Vector3d dir = cv.o2r_dir * Eigen::Vector3d::UnitX();  // object frame
  const double across = cv.radius * dir.cross(scene::kSymmetryAxis).norm();
  const int n = std::clamp(
      static_cast<int>(std::ceil(4.0 * geometry::kPi * across / std::sqrt(rho2))), 1, 720);
  for (int j = 1; j < n; ++j) {
    const Eigen::Quaterniond twisted =
        in.pose.orientation *
        Eigen::Quaterniond(Eigen::AngleAxisd(2.0 * geometry::kPi * j / n, scene::kSymmetryAxis));
    VotedPose copy = vp;
    copy.p = in.pose.position + cv.radius * ((twisted * cv.o2r_dir) * Eigen::Vector3d::UnitX());
    copy.q = twisted * cv.o2r_rot;
    copy.ring = true;
    out.push_back(copy);
  }
}

// Bins one ISM may fill: each holds at most one result, and most of a tiny bin size's bins hold
// one vote each, so the bins bound the memory before the results do.
constexpr std::size_t kBinsPerResult = 4;

// When an ISM's bins are searched side by side (IsmEvaluation::search_bins): after the first
// kProbeBins bins, if they evaluated at least kHeavyOrigins origins per bin. Handing a light
// search to a pool costs more than it saves (bench_recognition, "on a pool of 2": slices for
// every ISM from 10,000 votes up made the 17-level chain, one origin per bin, 115 -> 131 ms;
// slices for every ISM made the 2-object partial snapshot 0.30 -> 0.52 ms); the full story_1
// snapshots, ~40 origins per bin in their largest ISM, 14.3 -> 11.5 ms.
constexpr std::size_t kProbeBins = 32;
constexpr std::size_t kHeavyOrigins = 4;

// Origin clusters (IsmEvaluation::BinSearch::form_clusters): an origin joins a cluster of its
// bin, key and source whose first origin lies within kClusterRadiusM and whose rotation matrix
// within kClusterTurn (Frobenius) of its own, among the kClusterScan clusters formed last
// (bench_recognition, the full story_1 snapshots: 0.002-0.02 m and 0.02-0.2 all within 10 %,
// 0.01 m and 0.1 the fastest). The groups the clusters of one bin keep are at most
// RecognitionParameters::max_kept_groups; beyond, the others are narrowed again when asked.
constexpr double kClusterRadiusM = 0.01;
constexpr double kClusterTurn = 0.1;
constexpr std::size_t kClusterScan = 16;

enum class Excess { Votes, Bins, Results };

[[noreturn]] void too_many(const RecognitionParameters& p, Excess what) {
  const bool small_bins = p.bin_size_m < kDefaultBinSizeM;
  std::string limit;
  switch (what) {
    case Excess::Votes:
      limit = "cast more than " + std::to_string(p.max_votes) + " votes in one ISM";
      break;
    case Excess::Bins:
      limit = "fill more than " + std::to_string(kBinsPerResult * p.max_results) +
              " accumulator bins in one ISM";
      break;
    case Excess::Results:
      limit = "keep more than " + std::to_string(p.max_results) + " results";
      break;
  }
  throw InvalidArgument(
      small_bins ? "/bin_size" : "/objects",
      "the recognition would " + limit + "; " +
          (small_bins ? "use a larger bin_size (the default is 0.1 m)" : "send fewer objects"));
}

// At most the votes ISM m's evaluation casts over `objects` (inputs or observations: anything
// with a type; every member key of each one's type, ids aside): a level of ISMs casting fewer in
// all is evaluated on the calling thread.
template <class Objects>
std::size_t votes_to_cast(const CompiledIsm& m, const Objects& objects) {
  std::size_t votes = 0;
  for (const auto& in : objects) {
    auto it = m.members_by_type.find(in.type);
    if (it == m.members_by_type.end()) continue;
    for (int k : it->second) votes += m.members[static_cast<std::size_t>(k)].votes.size();
  }
  return votes;
}
// Handing the ISMs of one height to a pool costs more than it saves below this many votes
// (bench_recognition, "on a pool of 2").
constexpr std::size_t kMinPooledVotes = 4096;

// One evaluation of one ISM over the current inputs (§3), in stages: the votes (§3.1), the
// accumulator of bins (§3.2), the best origin of each bin with its supports (§3.3–3.4) and the
// merge of equal results (§3.5).
class IsmEvaluation {
 public:
  IsmEvaluation(const CompiledIsm& m, const std::vector<Input>& inputs,
                const RecognitionParameters& params, bool asr_ros, RecognitionStats& stats)
      : m_(m),
        inputs_(inputs),
        params_(params),
        stats_(stats),
        asr_ros_(asr_ros),
        simple_rater_(params.rater == Rater::Simple),
        exhaustive_(params.exhaustive),
        last_tie_(params.tie_break == TieBreak::Last),
        b_(params.bin_size_m),
        rho2_(0.75 * b_ * b_),  // ρ = (√3/2)·b, the bin diagonal's half
        alpha_(geometry::deg_to_rad(params.max_projection_angle_deg)),
        cos_alpha_(std::cos(alpha_)),
        cos_half_alpha_(std::cos(alpha_ / 2.0)),
        two_sigma2_(2.0 * (0.735534 * b_) * (0.735534 * b_)) {}

  std::vector<IsmResult> run() {
    cast_votes();
    stats_.votes_cast += vps_.size();
    if (vps_.empty()) return {};
    fill_bins();
    stats_.bins += bins_.size();
    const std::vector<int> order = bins_in_key_order();
    std::vector<std::optional<IsmResult>> best(order.size());
    search_bins(order, best);
    std::vector<IsmResult> results;
    for (auto& b : best) {
      if (b && b->confidence > 0.0) results.push_back(std::move(*b));
      if (results.size() > params_.max_results) too_many(params_, Excess::Results);
    }
    return merge_equal(std::move(results));
  }

 private:
  // Votes of one (member, source) pair in a bin, and a member's groups in a bin.
  struct Group {
    int member;
    int source;
    double weight;
    std::size_t begin, end;  // range in Bin::grouped
    // The box around the group's voted positions: an origin farther than ρ from it has no
    // vote of the group in its neighbourhood (a source's votes for one key cluster tightly).
    Eigen::Vector3d lo, hi;
    // The box around where the group's votes put their source in the reference frame
    // (radius·r2o_dir_x, one point per vote): the back-projection of every vote misses the
    // source by more than ρ when the source, seen from the origin's frame, lies farther
    // than ρ from it (see source_out_of_reach).
    Eigen::Vector3d ref_lo, ref_hi;
    Eigen::Vector3d at;  // the source's position (read side by side with the boxes)
  };
  struct MemberRange {
    int member;
    std::size_t begin, end;  // range in Bin::groups
    Eigen::Vector3d lo, hi;  // the box around its groups' boxes
  };
  struct BackProjection {
    Eigen::Vector3d dir;  // the vote's r2o_dir_x
    double radius;
    const CompiledVote* vote;
  };
  // A bin's parts lie side by side with every other bin's (IsmEvaluation's flat arrays).
  struct Bin {
    BinKey key;
    std::span<const int> votes;    // origin order (the order the votes were cast in)
    std::span<const int> grouped;  // by member, weight desc, source
    // The voted positions in `grouped` order: the neighbourhood test reads them without going
    // through the voted poses (most votes it reads are out of reach).
    std::span<const Eigen::Vector3d> positions;
    // What the support test reads of each vote in `grouped` order: most votes it back-projects
    // do not support the origin, and their voted poses are not read.
    std::span<const BackProjection> back;
    std::span<const Group> groups;         // Group::begin/end index `grouped`
    std::span<const MemberRange> members;  // MemberRange::begin/end index `groups`
  };

  // 1. Voting (§3.1): every source votes with every vote of each member key it can stand for.
  // The votes are cast in the order origins are tried in within a bin (§3.3): by member key
  // first for asr-ros models, then heavier sources first, source index, snapshot index, member,
  // vote — so the voted poses need no sort. Ring copies come last: they are no origins.
  void cast_votes() {
    max_radius_ = 0.0;
    std::vector<std::vector<int>> members_of(inputs_.size());  // the keys each source stands for
    keys_of_source_.assign(inputs_.size(), 0);
    for (std::size_t s = 0; s < inputs_.size(); ++s) {
      const Input& in = inputs_[s];
      auto it = m_.members_by_type.find(in.type);
      if (it == m_.members_by_type.end()) continue;
      for (int k : it->second) {
        if (!in.id.empty() && in.id != m_.members[static_cast<std::size_t>(k)].key.instance_id)
          continue;
        members_of[s].push_back(k);
      }
      keys_of_source_[s] = static_cast<int>(members_of[s].size());
    }
    std::vector<int> ranked(inputs_.size());  // heavier sources first, then by index
    for (std::size_t s = 0; s < ranked.size(); ++s) ranked[s] = static_cast<int>(s);
    std::stable_sort(ranked.begin(), ranked.end(),
                     [&](int a, int c) { return inputs_[a].weight > inputs_[c].weight; });
    std::vector<VotedPose> rings;
    if (asr_ros_) {
      for (std::size_t k = 0; k < m_.members.size(); ++k) {
        for (int s : ranked) {
          const auto& ks = members_of[static_cast<std::size_t>(s)];
          if (std::find(ks.begin(), ks.end(), static_cast<int>(k)) != ks.end())
            cast_member(s, static_cast<int>(k), rings);
        }
      }
    } else {
      for (int s : ranked) cast_source(s, members_of[static_cast<std::size_t>(s)], rings);
    }
    vps_.insert(vps_.end(), rings.begin(), rings.end());
  }
  // The votes of source s for the keys it stands for, by (snapshot index, member, vote).
  void cast_source(int s, const std::vector<int>& keys, std::vector<VotedPose>& rings) {
    if (keys.size() == 1) return cast_member(s, keys.front(), rings);
    std::vector<std::pair<int, int>> order;  // (member, vote)
    for (int k : keys) {
      for (int v : m_.members[static_cast<std::size_t>(k)].by_snapshot) order.emplace_back(k, v);
    }
    auto snapshot = [&](const std::pair<int, int>& mv) {
      return m_.members[static_cast<std::size_t>(mv.first)]
          .votes[static_cast<std::size_t>(mv.second)]
          .snapshot_index;
    };
    std::sort(order.begin(), order.end(), [&](const auto& a, const auto& c) {
      return std::tuple(snapshot(a), a.first, a.second) <
             std::tuple(snapshot(c), c.first, c.second);
    });
    for (const auto& [k, v] : order) cast_vote(s, k, v, rings);
    if (vps_.size() + rings.size() > params_.max_votes) too_many(params_, Excess::Votes);
  }
  void cast_member(int s, int k, std::vector<VotedPose>& rings) {
    for (int v : m_.members[static_cast<std::size_t>(k)].by_snapshot) cast_vote(s, k, v, rings);
    if (vps_.size() + rings.size() > params_.max_votes) too_many(params_, Excess::Votes);
  }
  void cast_vote(int s, int k, int v, std::vector<VotedPose>& rings) {
    const Input& in = inputs_[static_cast<std::size_t>(s)];
    const CompiledVote& cv =
        m_.members[static_cast<std::size_t>(k)].votes[static_cast<std::size_t>(v)];
    max_radius_ = std::max(max_radius_, cv.radius);
    VotedPose vp;
    // R(q_s·q_dir)·e_x = R(q_s)·(R(q_dir)·e_x): one matrix product per vote.
    vp.p = in.pose.position + cv.radius * (in.rotation * cv.o2r_dir_x);
    vp.q = in.pose.orientation * cv.o2r_rot;
    vp.member = k;
    vp.source = s;
    vp.vote = v;
    vp.snapshot = cv.snapshot_index;
    vp.weight = in.weight;
    vps_.push_back(vp);
    if (in.symmetry_axis.squaredNorm() > 0) add_ring(in, cv, vp, rho2_, rings);
  }

  // 2. The accumulator over positions (§3.2). Each bin keeps its votes grouped by member, then
  // by source (heavier sources first), computed once; the bins' parts in flat arrays, bin after
  // bin (numbered in the order the bins were first voted into).
  void fill_bins() {
    const std::size_t n = vps_.size();
    std::vector<int> bin_of_vote(n);
    std::vector<BinKey> keys;
    std::vector<std::size_t> start;  // votes per bin, then where each bin's begin
    for (std::size_t i = 0; i < n; ++i) {
      const BinKey k{bin_index(vps_[i].p.x(), b_), bin_index(vps_[i].p.y(), b_),
                     bin_index(vps_[i].p.z(), b_)};
      const auto [bin, inserted] = bin_of_.insert(k, static_cast<int>(keys.size()));
      if (inserted) {
        if (keys.size() >= kBinsPerResult * params_.max_results) too_many(params_, Excess::Bins);
        keys.push_back(k);
        start.push_back(0);
      }
      bin_of_vote[i] = bin;
      ++start[static_cast<std::size_t>(bin)];
    }
    std::size_t sum = 0;
    for (std::size_t& c : start) sum += std::exchange(c, sum);
    start.push_back(n);
    std::vector<std::size_t> cursor(start.begin(), start.end() - 1);
    votes_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      votes_[cursor[static_cast<std::size_t>(bin_of_vote[i])]++] = static_cast<int>(i);
    grouped_.resize(n);
    positions_.resize(n);
    back_.resize(n);
    groups_.clear();
    members_.clear();
    std::vector<std::pair<std::size_t, std::size_t>> group_start, member_start;
    for (std::size_t b = 0; b < keys.size(); ++b) {
      group_start.emplace_back(groups_.size(), 0);
      member_start.emplace_back(members_.size(), 0);
      group_votes(start[b], start[b + 1]);
      group_start.back().second = groups_.size();
      member_start.back().second = members_.size();
    }
    bins_.resize(keys.size());
    for (std::size_t b = 0; b < keys.size(); ++b) {
      const std::size_t begin = start[b], size = start[b + 1] - start[b];
      Bin& bin = bins_[b];
      bin.key = keys[b];
      bin.votes = std::span<const int>(votes_).subspan(begin, size);
      bin.grouped = std::span<const int>(grouped_).subspan(begin, size);
      bin.positions = std::span<const Eigen::Vector3d>(positions_).subspan(begin, size);
      bin.back = std::span<const BackProjection>(back_).subspan(begin, size);
      const auto [g0, g1] = group_start[b];
      const auto [m0, m1] = member_start[b];
      bin.groups = std::span<const Group>(groups_).subspan(g0, g1 - g0);
      bin.members = std::span<const MemberRange>(members_).subspan(m0, m1 - m0);
    }
  }
  // The grouped votes, positions, back-projections, groups and member ranges of the bin whose
  // votes are votes_[begin, end).
  void group_votes(std::size_t begin, std::size_t end) {
    const auto& vps = vps_;
    const auto grouped = std::span<int>(grouped_).subspan(begin, end - begin);
    const auto positions = std::span<Eigen::Vector3d>(positions_).subspan(begin, end - begin);
    const auto back = std::span<BackProjection>(back_).subspan(begin, end - begin);
    std::copy(votes_.begin() + static_cast<std::ptrdiff_t>(begin),
              votes_.begin() + static_cast<std::ptrdiff_t>(end), grouped.begin());
    const auto by_group = [&](int a, int c) {
      if (vps[a].member != vps[c].member) return vps[a].member < vps[c].member;
      if (vps[a].weight != vps[c].weight) return vps[a].weight > vps[c].weight;
      if (vps[a].source != vps[c].source) return vps[a].source < vps[c].source;
      return a < c;
    };
    // Origin order is already this order for asr-ros models (member key first).
    if (!std::is_sorted(grouped.begin(), grouped.end(), by_group))
      std::sort(grouped.begin(), grouped.end(), by_group);
    for (std::size_t i = 0; i < grouped.size(); ++i) {
      const VotedPose& vp = vps[grouped[i]];
      positions[i] = vp.p;
      const CompiledVote& cv =
          m_.members[static_cast<std::size_t>(vp.member)].votes[static_cast<std::size_t>(vp.vote)];
      back[i] = BackProjection{cv.r2o_dir_x, cv.radius, &cv};
    }
    const std::size_t group_base = groups_.size(), member_base = members_.size();
    for (std::size_t i = 0; i < grouped.size();) {
      const VotedPose& first = vps[grouped[i]];
      std::size_t j = i + 1;
      while (j < grouped.size() && vps[grouped[j]].member == first.member &&
             vps[grouped[j]].source == first.source) {
        ++j;
      }
      const std::size_t g = groups_.size() - group_base;  // the bin's group number
      if (members_.size() == member_base || members_.back().member != first.member)
        members_.push_back(MemberRange{first.member, g, g, positions[i], positions[i]});
      const Eigen::Vector3d at = back[i].radius * back[i].dir;
      Group grp{first.member,
                first.source,
                first.weight,
                i,
                j,
                positions[i],
                positions[i],
                at,
                at,
                inputs_[static_cast<std::size_t>(first.source)].pose.position};
      for (std::size_t t = i + 1; t < j; ++t) {
        grp.lo = grp.lo.cwiseMin(positions[t]);
        grp.hi = grp.hi.cwiseMax(positions[t]);
        const Eigen::Vector3d w = back[t].radius * back[t].dir;
        grp.ref_lo = grp.ref_lo.cwiseMin(w);
        grp.ref_hi = grp.ref_hi.cwiseMax(w);
      }
      groups_.push_back(grp);
      MemberRange& range = members_.back();
      range.end = g + 1;
      range.lo = range.lo.cwiseMin(grp.lo);
      range.hi = range.hi.cwiseMax(grp.hi);
      i = j;
    }
  }
  std::vector<int> bins_in_key_order() const {
    std::vector<int> order(bins_.size());
    for (std::size_t i = 0; i < bins_.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(),
              [&](int a, int c) { return bins_[a].key < bins_[c].key; });
    return order;
  }

  // 3. The best origin of each bin (§3.3). Bins do not depend on each other: with an executor,
  // slices of them are searched side by side, each slice with a BinSearch of its own (its work
  // space and counters); the accumulator is only read.
  class BinSearch {
   public:
    explicit BinSearch(const IsmEvaluation& ev)
        : m_(ev.m_),
          inputs_(ev.inputs_),
          params_(ev.params_),
          asr_ros_(ev.asr_ros_),
          simple_rater_(ev.simple_rater_),
          exhaustive_(ev.exhaustive_),
          last_tie_(ev.last_tie_),
          rho2_(ev.rho2_),
          alpha_(ev.alpha_),
          cos_alpha_(ev.cos_alpha_),
          cos_half_alpha_(ev.cos_half_alpha_),
          two_sigma2_(ev.two_sigma2_),
          vps_(ev.vps_),
          keys_of_source_(ev.keys_of_source_),
          max_radius_(ev.max_radius_),
          bins_(ev.bins_),
          bin_of_(ev.bin_of_),
          floor_(ev.exhaustive_ || ev.m_.parent >= 0 || !(ev.params_.min_confidence > 0.0)
                     ? -1.0
                     : ev.params_.min_confidence - kThresholdMargin) {}
    // Origins evaluated and support tests of this search.
    const RecognitionStats& stats() const { return stats_; }

    // The member keys voting in the bins around `here` (all bins when exhaustive), each with its
    // best weight there, heaviest first: heavy keys first tighten the bound soonest.
    void gather_neighbourhood(const Bin& here) {
      std::vector<int>& neighbours = neighbours_;
      neighbours.clear();
      if (exhaustive_) {
        for (std::size_t i = 0; i < bins_.size(); ++i) neighbours.push_back(static_cast<int>(i));
      } else {
        for (long long dx = -1; dx <= 1; ++dx)
          for (long long dy = -1; dy <= 1; ++dy)
            for (long long dz = -1; dz <= 1; ++dz) {
              const int nb =
                  bin_of_.find(BinKey{here.key.x + dx, here.key.y + dy, here.key.z + dz});
              if (nb >= 0) neighbours.push_back(nb);
            }
      }
      max_weight_.resize(m_.members.size(), 0.0);
      reach_.resize(m_.members.size(), 0.0);
      member_lists_.resize(m_.members.size());
      for (int k : member_order_) {
        max_weight_[k] = 0.0;
        member_lists_[k].clear();
      }
      member_order_.clear();
      for (int nb : neighbours) {
        const Bin& other = bins_[static_cast<std::size_t>(nb)];
        for (std::size_t r = 0; r < other.members.size(); ++r) {
          const int k = other.members[r].member;
          if (member_lists_[k].empty()) member_order_.push_back(k);
          member_lists_[k].emplace_back(nb, r);
          max_weight_[k] = std::max(max_weight_[k], other.groups[other.members[r].begin].weight);
        }
      }
      std::sort(member_order_.begin(), member_order_.end(), [&](int a, int c) {
        if (max_weight_[a] != max_weight_[c]) return max_weight_[a] > max_weight_[c];
        return a < c;
      });
      total_weight_ = 0.0;
      for (int k : member_order_) total_weight_ += max_weight_[k];
    }
    // What origin o could reach at best: its weight plus the best weight of every other member key
    // nearby (scores never exceed the source weight).
    double optimistic_weight(const VotedPose& o) const {
      return o.weight + total_weight_ - max_weight_[o.member];
    }

    // The best origin of a bin, by branch and bound over its origins (every origin scored alone
    // when exhaustive).
    std::optional<IsmResult> best_origin(const Bin& here) {
      gather_neighbourhood(here);
      if (!exhaustive_) form_clusters(here);
      double bin_bound = 0.0;
      for (int o : here.votes)
        bin_bound = std::max(bin_bound, optimistic_weight(vps_[o]) / m_.expected_max_weight);
      if (bin_bound < floor_) return std::nullopt;  // no origin reaches the acceptance threshold
      std::optional<IsmResult> best;
      const VotedPose* previous = nullptr;
      for (std::size_t i = 0; i < here.votes.size(); ++i) {
        stop_if_requested(params_.stop);
        const VotedPose& o = vps_[here.votes[i]];
        if (o.ring) break;  // the rest of the bin are ring copies
        if (previous && previous->member == o.member &&
            (previous->p - o.p).norm() < geometry::kPoseEpsM &&
            geometry::angular_distance(previous->q, o.q) < geometry::kPoseEpsRad) {
          continue;  // the same origin again: the same result
        }
        previous = &o;
        // An origin must beat the best so far (First) or at least equal it (Last), and reach the
        // acceptance threshold where one applies (floor_).
        const double bar = std::max(
            floor_,
            best ? best->confidence + (last_tie_ ? -kImprovementEps : kImprovementEps) : -1.0);
        candidates_.clear();
        if (exhaustive_) {
          ++stats_.origins_evaluated;
          collect_all_supports(o, candidates_);
        } else {
          if (optimistic_weight(o) / m_.expected_max_weight <= bar) continue;
          Cluster& cluster = clusters_[static_cast<std::size_t>(cluster_of_[i])];
          if (!narrow(cluster, bar)) continue;
          const double reach = reach_weight(cluster, o);
          if (reach / m_.expected_max_weight <= bar) continue;
          ++stats_.origins_evaluated;
          if (!collect_supports(cluster, o, reach, bar * m_.expected_max_weight, candidates_))
            continue;
        }
        const double weight = assign(o, candidates_);
        if (!best || weight / m_.expected_max_weight > bar) best = result_of(o, weight);
        if (last_tie_) continue;  // a later origin may still tie
        if (best->confidence >= kEarlyStopConfidence) break;
        if (!exhaustive_ && best->confidence >= bin_bound - kImprovementEps) break;
      }
      return best;
    }

    // Every supporting source of origin o for each other member key (the exhaustive search).
    void collect_all_supports(const VotedPose& o, std::vector<Support>& out) {
      const Eigen::Matrix3d R_o = o.q.toRotationMatrix();
      for (int k : member_order_) {
        if (k == o.member || max_weight_[k] == 0.0) continue;
        for (const auto& [nb, r] : member_lists_[k]) {
          const Bin& other = bins_[static_cast<std::size_t>(nb)];
          const MemberRange& range = other.members[r];
          for (std::size_t g = range.begin; g < range.end; ++g) {
            const Group& grp = other.groups[g];
            if (grp.source == o.source) continue;
            const double score = group_score(o, R_o, other, grp);
            if (score > -std::numeric_limits<double>::infinity())
              out.push_back(Support{k, grp.source, score});
          }
        }
      }
    }

    // 3a. Origin clusters. The origins of one bin with the same member key and source differ
    // only by the demonstration their vote came from, and most lie within millimetres and a few
    // degrees of each other. Such a cluster keeps, key by key, the groups of votes that may
    // support one of its origins (near enough and with the source within reach in the origin's
    // frame, for every origin of the cluster at once: cluster_may_support), found once for all
    // of them and only as far as a bar asks (narrow); each origin then tests only those.
    struct Reachable {
      int bin;
      std::size_t group;
    };
    struct ClusterKey {
      int member;
      std::size_t begin, end;  // range in Cluster::reachable
      double weight;           // the best weight there (0: no group)
    };
    struct Cluster {
      int member = -1, source = -1;
      double weight = 0.0;
      Eigen::Vector3d centre;    // the first origin's position
      Eigen::Matrix3d rotation;  // and rotation matrix
      double radius = 0.0;       // of every origin's position from the centre (m)
      double turn = 0.0;         // of every origin's rotation matrix from `rotation` (Frobenius)
      double stretch = 0.0;      // max |‖q‖² − 1| of its origins' quaternions
      std::vector<ClusterKey> keys;      // the keys narrowed so far, in member_order_
      std::vector<Reachable> reachable;  // their groups, key by key, in the search's order
      double known = 0.0;                // Σ of their best weights
    };
    void form_clusters(const Bin& here) {
      used_clusters_ = 0;
      reachable_kept_ = 0;
      cluster_of_.assign(here.votes.size(), -1);
      for (std::size_t i = 0; i < here.votes.size(); ++i) {
        const VotedPose& o = vps_[here.votes[i]];
        if (o.ring) break;
        const Eigen::Matrix3d R = o.q.toRotationMatrix();
        const double stretch = std::abs(o.q.squaredNorm() - 1.0);
        int joined = -1;
        for (std::size_t c = used_clusters_; c-- > 0 && used_clusters_ - c <= kClusterScan;) {
          Cluster& cl = clusters_[c];
          if (cl.member != o.member || cl.source != o.source) continue;
          const double d = (o.p - cl.centre).norm();
          const double t = (R - cl.rotation).norm();
          if (d > kClusterRadiusM || t > kClusterTurn) continue;
          cl.radius = std::max(cl.radius, d);
          cl.turn = std::max(cl.turn, t);
          cl.stretch = std::max(cl.stretch, stretch);
          joined = static_cast<int>(c);
          break;
        }
        if (joined < 0) {
          if (used_clusters_ == clusters_.size()) clusters_.emplace_back();
          Cluster& cl = clusters_[used_clusters_];
          cl.member = o.member;
          cl.source = o.source;
          cl.weight = o.weight;
          cl.centre = o.p;
          cl.rotation = R;
          cl.radius = cl.turn = 0.0;
          cl.stretch = stretch;
          cl.keys.clear();
          cl.reachable.clear();
          cl.known = 0.0;
          joined = static_cast<int>(used_clusters_++);
        }
        cluster_of_[i] = joined;
      }
      // What the keys not narrowed yet may add at most, from the j-th key of member_order_ on.
      rest_weight_.assign(member_order_.size() + 1, 0.0);
      for (std::size_t j = member_order_.size(); j-- > 0;)
        rest_weight_[j] = rest_weight_[j + 1] + max_weight_[member_order_[j]];
    }
    // What any origin of the cluster could reach at most.
    double cluster_bound(const Cluster& cl) const {
      const std::size_t j = cl.keys.size();
      double rest = rest_weight_[j];
      for (std::size_t t = j; t < member_order_.size(); ++t) {
        if (member_order_[t] == cl.member) rest -= max_weight_[cl.member];
      }
      return cl.weight + cl.known + rest;
    }
    // Narrows the cluster key by key until no origin of it can pass `bar` (a confidence) or
    // every key is narrowed; whether one still may.
    bool narrow(Cluster& cl, double bar) {
      while (cluster_bound(cl) / m_.expected_max_weight > bar) {
        if (cl.keys.size() == member_order_.size()) return true;
        if (reachable_kept_ > params_.max_kept_groups) forget_others(cl);
        const std::size_t before = cl.reachable.size();
        add_cluster_key(cl, member_order_[cl.keys.size()]);
        reachable_kept_ += cl.reachable.size() - before;
      }
      return false;
    }
    // Drops what every cluster but `keep` found (a bin with very many clusters and groups).
    void forget_others(const Cluster& keep) {
      for (std::size_t c = 0; c < used_clusters_; ++c) {
        Cluster& cl = clusters_[c];
        if (&cl == &keep) continue;
        cl.keys.clear();
        cl.reachable.clear();
        cl.reachable.shrink_to_fit();
        cl.known = 0.0;
      }
      reachable_kept_ = keep.reachable.size();
    }
    void add_cluster_key(Cluster& cl, int k) {
      ClusterKey key{k, cl.reachable.size(), cl.reachable.size(), 0.0};
      if (k != cl.member) {
        const ClusterReach reach = cluster_reach(cl);
        for (const auto& [nb, r] : member_lists_[k]) {
          const Bin& other = bins_[static_cast<std::size_t>(nb)];
          const MemberRange& range = other.members[r];
          if (!near_box(cl.centre, range.lo, range.hi, reach.near)) continue;
          for (std::size_t g = range.begin; g < range.end; ++g) {
            const Group& grp = other.groups[g];
            if (grp.source == cl.source || !cluster_may_support(cl, reach, grp)) continue;
            cl.reachable.push_back(Reachable{nb, g});
            key.weight = std::max(key.weight, grp.weight);
          }
        }
      }
      key.end = cl.reachable.size();
      cl.known += key.weight;
      cl.keys.push_back(key);
    }
    // How far the cluster's centre may be from what supports one of its origins.
    struct ClusterReach {
      double near;   // from a group's voted positions
      double frame;  // from a group's source seen from the centre's frame, without the turn
    };
    ClusterReach cluster_reach(const Cluster& cl) const {
      const double rho = std::sqrt(rho2_ + kBoxSlackM2);
      const double norm = 1.0 + 2.0 * cl.stretch + 1e-12;  // of any origin's rotation matrix
      const double frame = std::sqrt(rho2_) + frame_margin(2.0 * cl.stretch + 1e-12) +
                           norm * (cl.radius + 1e-12) + 1e-9;
      return ClusterReach{rho + cl.radius + 1e-9, frame};
    }
    // Whether a vote of `grp` may support some origin o of the cluster: o lies within `radius`
    // of the centre c, and R_o within `turn` of R_c (Frobenius, at least the spectral norm), so
    // for the group's source s, R_oᵀ(s − o) lies within turn·|s − c| + ‖R_o‖·radius of
    // R_cᵀ(s − c); source_out_of_reach's test for o, widened by that, for all of them at once.
    bool cluster_may_support(const Cluster& cl, const ClusterReach& reach, const Group& grp) const {
      if (!near_box(cl.centre, grp.lo, grp.hi, reach.near)) return false;
      const Eigen::Vector3d y = grp.at - cl.centre;
      const Eigen::Vector3d x = cl.rotation.transpose() * y;
      const Eigen::Vector3d gap = (grp.ref_lo - x).cwiseMax(x - grp.ref_hi).cwiseMax(0.0);
      double within = reach.frame;  // a cluster of one rotation (most hold one origin): no turn
      if (cl.turn > 0.0) within += (cl.turn + 1e-12) * y.norm() * (1.0 + 1e-12);
      return gap.squaredNorm() <= within * within;
    }

    // 3b. One origin against its cluster's groups: what it could reach at best, each key
    // counted with the best weight of the groups whose votes come within ρ of it (reach_, per
    // member; 0: none).
    double reach_weight(const Cluster& cl, const VotedPose& o) {
      double sum = o.weight;
      for (const ClusterKey& key : cl.keys) {
        double best = 0.0;
        for (std::size_t t = key.begin; t < key.end; ++t) {
          const Reachable& at = cl.reachable[t];
          const Group& grp = bins_[static_cast<std::size_t>(at.bin)].groups[at.group];
          if (grp.weight > best && near_box(o.p, grp.lo, grp.hi)) best = grp.weight;
        }
        reach_[key.member] = best;
        sum += best;
      }
      return sum;
    }

    // The supporting sources of origin o for each other member key, among its cluster's groups.
    // False as soon as the bound proves o cannot reach `target` (a weight): `optimistic` starts
    // as what o can reach at most (reach_weight) and is what it could still reach if every key
    // not yet examined contributed its best weight.
    bool collect_supports(const Cluster& cl, const VotedPose& o, double optimistic, double target,
                          std::vector<Support>& out) {
      const Eigen::Matrix3d R_o = o.q.toRotationMatrix();
      ref_margin_ = reference_margin(o.q);
      for (const ClusterKey& key : cl.keys) {
        const int k = key.member;
        if (reach_[k] == 0.0) continue;
        double best_k = 0.0;
        // The best score of a supporting source that no other key can claim (the lowest source
        // index among equal ones): a source of this key scoring less cannot win the assignment
        // against it (scores never exceed weights), nor one scoring the same with a higher index
        // (the Simple rater, whose scores are the weights).
        double claimed = -std::numeric_limits<double>::infinity();
        int claimed_by = -1;
        for (std::size_t t = key.begin; t < key.end; ++t) {
          const Bin& other = bins_[static_cast<std::size_t>(cl.reachable[t].bin)];
          const Group& grp = other.groups[cl.reachable[t].group];
          if (keys_of_source_[grp.source] == 1 &&
              (grp.weight < claimed ||
               (simple_rater_ && grp.weight == claimed && grp.source > claimed_by))) {
            continue;
          }
          const double score = group_score(o, R_o, other, grp);
          if (score > -std::numeric_limits<double>::infinity()) {
            out.push_back(Support{k, grp.source, score});
            best_k = std::max(best_k, score);
            if (keys_of_source_[grp.source] == 1 &&
                (score > claimed || (score == claimed && grp.source < claimed_by))) {
              claimed = score;
              claimed_by = grp.source;
            }
          }
        }
        optimistic += best_k - reach_[k];
        if (optimistic <= target) return false;
      }
      return true;
    }

    // The best score (§3.4) of the source of `grp` supporting origin o as its member key through
    // one of its votes in `other`; −∞ if none supports it.
    double group_score(const VotedPose& o, const Eigen::Matrix3d& R_o, const Bin& other,
                       const Group& grp) {
      const Input& s = inputs_[static_cast<std::size_t>(grp.source)];
      double best = -std::numeric_limits<double>::infinity();
      if (!exhaustive_ && !near_box(o.p, grp.lo, grp.hi)) return best;
      if (!exhaustive_ && source_out_of_reach(o, R_o, s, grp)) return best;
      const bool strict = asr_ros_;
      const double rho2 = rho2_;
      for (std::size_t idx = grp.begin; idx < grp.end; ++idx) {
        const double d2 = (other.positions[idx] - o.p).squaredNorm();
        if (strict ? d2 >= rho2 : d2 > rho2) continue;
        const BackProjection& b = other.back[idx];
        ++stats_.support_tests;
        const Eigen::Vector3d predicted = o.p + b.radius * (R_o * b.dir);
        const double e2 = (s.pose.position - predicted).squaredNorm();
        if (e2 > rho2_) continue;
        const auto angle = support_angle(s, o, R_o, *b.vote, !simple_rater_);
        if (!angle) continue;
        if (simple_rater_) {
          best = s.weight;
          if (exhaustive_) continue;
          break;  // every supporting vote of this source scores the same
        }
        best = std::max(
            best,
            s.weight - 1.0 + std::exp(-e2 / two_sigma2_) * geometry::kernel(*angle, 2.0 * alpha_));
      }
      return best;
    }

    // Whether no vote of the group can back-project from origin o to within ρ of its source s.
    // A vote puts s at o.p + r·R_o·d; with y = s.p − o.p, |y − r·R_o·d| = |R_oᵀy − r·d| for an
    // orthonormal R_o, so s is out of every vote's reach when R_oᵀy lies farther than ρ from the
    // box of the votes' r·d. R_o comes from a product of quaternions normalised to within 1e-6
    // and may be off orthonormal by ε: ref_margin_ widens ρ by what that and rounding can move.
    bool source_out_of_reach(const VotedPose& o, const Eigen::Matrix3d& R_o, const Input& s,
                             const Group& grp) const {
      const Eigen::Vector3d x = R_o.transpose() * (s.pose.position - o.p);
      const Eigen::Vector3d gap = (grp.ref_lo - x).cwiseMax(x - grp.ref_hi).cwiseMax(0.0);
      const double reach = std::sqrt(rho2_) + ref_margin_;
      return gap.squaredNorm() > reach * reach;
    }
    // For q with |q|² = 1 + δ, Eigen's R(q) = R(q̂) + δ·(R(q̂) − I): off a rotation by at most
    // 2|δ| (spectral norm). A supporting vote has |y| ≤ (1 + ε)·r + ρ, so the distance seen in the
    // origin's frame is off by at most ε·(|y| + r) ≤ ε·(2.01·r_max + ρ); 1e-9 m covers rounding.
    double reference_margin(const Eigen::Quaterniond& q) const {
      return frame_margin(2.0 * std::abs(q.squaredNorm() - 1.0) + 1e-12);
    }
    // ε·(2.01·r_max + ρ) + 1e-9: how far a supporting vote's distance, seen in a frame whose
    // rotation matrix is off a rotation by at most ε (spectral norm), may be off.
    double frame_margin(double eps) const {
      return eps * (2.01 * max_radius_ + std::sqrt(rho2_)) + 1e-9;
    }

    // Whether the box [lo, hi] may hold a position within ρ of p. The box's distance is at most
    // any inside position's, operation by operation in floating point too; the slack keeps the
    // skip exact whatever order the squares are summed in.
    bool near_box(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                  const Eigen::Vector3d& hi) const {
      const Eigen::Vector3d gap = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
      return gap.squaredNorm() <= rho2_ + kBoxSlackM2;
    }
    // Whether the box may hold a position within `reach` of p.
    static bool near_box(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                         const Eigen::Vector3d& hi, double reach) {
      const Eigen::Vector3d gap = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
      return gap.squaredNorm() <= reach * reach;
    }

    // The angle between the source's orientation and the one vote v predicts from origin o, if
    // within the projection angle α (only the x axis as asr-ros compares; only the symmetry axis
    // of a rotation-invariant source; else the whole rotation). Without `with_angle` (the Simple
    // rater, which does not weigh it) only whether it is within: 0.
    std::optional<double> support_angle(const Input& s, const VotedPose& o,
                                        const Eigen::Matrix3d& R_o, const CompiledVote& v,
                                        bool with_angle) const {
      if (asr_ros_) {
        const double c = std::clamp((R_o * v.r2o_rot_x).dot(s.x_axis), -1.0, 1.0);
        if (!(c > cos_alpha_)) return std::nullopt;
        return with_angle ? std::acos(c) : 0.0;
      }
      if (s.symmetry_axis.squaredNorm() > 0) {
        const double c = std::clamp((R_o * v.r2o_rot_y).dot(s.symmetry_axis), -1.0, 1.0);
        if (!(c > cos_alpha_)) return std::nullopt;
        return with_angle ? std::acos(c) : 0.0;
      }
      const double w = std::abs((s.pose.orientation.conjugate() * o.q * v.r2o_rot).w());
      if (!(w > cos_half_alpha_)) return std::nullopt;
      return with_angle ? 2.0 * std::acos(std::min(1.0, w)) : 0.0;
    }

    // The assignment (§3.3): one supporting source per key, one key per source, greedy by score;
    // its weight (o's and the chosen supports' scores, summed in member order), the supports in
    // chosen_ (a result is made of them only when it is the best so far: result_of).
    double assign(const VotedPose& o, std::vector<Support>& candidates) {
      std::sort(candidates.begin(), candidates.end(), [](const Support& a, const Support& c) {
        if (a.score != c.score) return a.score > c.score;
        if (a.member != c.member) return a.member < c.member;
        return a.source < c.source;
      });
      auto& member_used = member_used_;
      auto& source_used = source_used_;
      member_used.assign(m_.members.size(), 0);
      source_used.assign(inputs_.size(), 0);
      member_used[static_cast<std::size_t>(o.member)] = 1;
      source_used[static_cast<std::size_t>(o.source)] = 1;
      chosen_.clear();
      for (const Support& c : candidates) {
        if (member_used[c.member] || source_used[c.source]) continue;
        member_used[c.member] = 1;
        source_used[c.source] = 1;
        chosen_.push_back(c);
      }
      std::sort(chosen_.begin(), chosen_.end(),
                [](const Support& a, const Support& c) { return a.member < c.member; });
      double sum = o.weight;
      for (const Support& a : chosen_) sum += a.score;
      return sum;
    }
    IsmResult result_of(const VotedPose& o, double sum) const {
      IsmResult r;
      r.supports = chosen_;
      r.reference = Pose(o.p, o.q);
      r.confidence = sum / m_.expected_max_weight;
      r.weight = sum;
      r.origin_member = o.member;
      r.origin_source = o.source;
      r.origin_snapshot = o.snapshot;
      r.origin_vote = o.vote;
      r.origin_weight = o.weight;
      return r;
    }

   private:
    const CompiledIsm& m_;
    const std::vector<Input>& inputs_;
    const RecognitionParameters& params_;
    const bool asr_ros_, simple_rater_, exhaustive_, last_tie_;
    const double rho2_, alpha_, cos_alpha_, cos_half_alpha_, two_sigma2_;
    const std::vector<VotedPose>& vps_;
    const std::vector<int>& keys_of_source_;
    const double max_radius_;
    const std::vector<Bin>& bins_;
    const BinIndex& bin_of_;
    // The root ISM's results below the acceptance threshold are dropped (min_confidence): its
    // origins must reach it less a margin far above the rounding of a bound (-1: none).
    const double floor_;
    RecognitionStats stats_;
    double ref_margin_ = 0.0;  // of the origin in hand (reference_margin)
    // The neighbourhood of the bin being evaluated.
    std::vector<double> max_weight_;  // per member
    std::vector<double> reach_;       // per member, for the origin in hand (reach_weight)
    std::vector<std::vector<std::pair<int, std::size_t>>> member_lists_;  // (bin, member range)
    std::vector<int> neighbours_;                                         // the bins around it
    std::vector<int> member_order_;
    double total_weight_ = 0.0;
    std::vector<double> rest_weight_;  // suffix sums of max_weight_ over member_order_
    // The origin clusters of the bin (the first used_clusters_ of clusters_, kept for their
    // memory) and the cluster of each origin, by its index in Bin::votes.
    std::vector<Cluster> clusters_;
    std::size_t used_clusters_ = 0;
    std::size_t reachable_kept_ = 0;  // Σ of their reachable groups
    std::vector<int> cluster_of_;
    // Work space of one origin.
    std::vector<Support> candidates_, chosen_;
    std::vector<char> member_used_, source_used_;
  };

  // Stage 3 over every bin, in `order`. A sample of the bins, spread over the order, is searched
  // on this thread first; if it shows a heavy search (many origins evaluated per bin), the rest
  // are handed out in slices to the executor, each slice with a BinSearch of its own. Which
  // bins run where does not change any bin's result.
  void search_bins(const std::vector<int>& order, std::vector<std::optional<IsmResult>>& best) {
    auto search = [&](BinSearch& with, std::size_t i) {
      best[i] = with.best_origin(bins_[static_cast<std::size_t>(order[i])]);
    };
    BinSearch here(*this);
    const std::size_t stride = std::max<std::size_t>(1, order.size() / kProbeBins);
    std::vector<std::size_t> rest;
    for (std::size_t i = 0; i < order.size(); ++i) {
      if (i % stride == 0) {
        search(here, i);
      } else {
        rest.push_back(i);
      }
    }
    const std::size_t probed = order.size() - rest.size();
    Executor& executor = params_.executor ? *params_.executor : inline_executor();
    const bool heavy = here.stats().origins_evaluated >= kHeavyOrigins * probed;
    const std::size_t slices =
        heavy && executor.concurrency() > 1 ? std::min(rest.size(), executor.concurrency()) : 1;
    std::vector<RecognitionStats> slice_stats(slices);
    executor.run(slices, [&](std::size_t t) {
      BinSearch mine(*this);
      for (std::size_t r = t; r < rest.size(); r += slices) search(mine, rest[r]);
      slice_stats[t] = mine.stats();
    });
    slice_stats.push_back(here.stats());
    for (const auto& st : slice_stats) {
      stats_.origins_evaluated += st.origins_evaluated;
      stats_.support_tests += st.support_tests;
    }
  }

  // 4. Results with equal reference poses merge, keeping the higher confidence (§3.5).
  static std::vector<IsmResult> merge_equal(std::vector<IsmResult> results) {
    std::vector<int> order(results.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(), [&](int a, int c) {
      return results[a].reference.position.x() < results[c].reference.position.x();
    });
    std::vector<char> dropped(results.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
      if (dropped[order[i]]) continue;
      for (std::size_t j = i + 1; j < order.size(); ++j) {
        const auto& a = results[order[i]];
        const auto& c = results[order[j]];
        if (c.reference.position.x() - a.reference.position.x() > geometry::kPoseEpsM) break;
        if (dropped[order[j]] || !pose_equal(a.reference, c.reference)) continue;
        const bool keep_first = a.confidence >= c.confidence;
        dropped[keep_first ? order[j] : order[i]] = 1;
        if (!keep_first) break;
      }
    }
    std::vector<IsmResult> merged;
    for (std::size_t i = 0; i < results.size(); ++i) {
      if (!dropped[i]) merged.push_back(std::move(results[i]));
    }
    return merged;
  }

  const CompiledIsm& m_;
  const std::vector<Input>& inputs_;
  const RecognitionParameters& params_;
  RecognitionStats& stats_;
  const bool asr_ros_, simple_rater_, exhaustive_, last_tie_;
  const double b_, rho2_, alpha_, cos_alpha_, cos_half_alpha_, two_sigma2_;

  std::vector<VotedPose> vps_;
  std::vector<int> keys_of_source_;  // member keys each source can stand for (> 1: wildcard id)
  double max_radius_ = 0.0;          // of the votes cast
  std::vector<Bin> bins_;
  BinIndex bin_of_;
  // The bins' parts (Bin's spans point into them).
  std::vector<int> votes_, grouped_;
  std::vector<Eigen::Vector3d> positions_;
  std::vector<BackProjection> back_;
  std::vector<Group> groups_;
  std::vector<MemberRange> members_;
};

std::vector<IsmResult> Recognizer::Impl::evaluate(const CompiledIsm& m,
                                                  const std::vector<Input>& inputs,
                                                  const RecognitionParameters& params,
                                                  RecognitionStats& stats) const {
  return IsmEvaluation(m, inputs, params, compat == Compatibility::AsrRos, stats).run();
}

std::vector<IsmResult> Recognizer::Impl::evaluate_voters(std::size_t i,
                                                         const std::vector<Input>& inputs,
                                                         const RecognitionParameters& params,
                                                         RecognitionStats& stats,
                                                         RecognitionCache::Impl* cache) const {
  const CompiledIsm& m = isms[i];
  std::vector<int> index;  // voter → input
  std::vector<Input> voters;
  for (std::size_t s = 0; s < inputs.size(); ++s) {
    if (!m.members_by_type.count(inputs[s].type)) continue;
    index.push_back(static_cast<int>(s));
    voters.push_back(inputs[s]);
  }
  std::vector<IsmResult> results;
  auto* entry = cache ? &cache->entries[i] : nullptr;
  if (entry && entry->valid && entry->inputs.size() == voters.size() &&
      std::equal(voters.begin(), voters.end(), entry->inputs.begin(), same_input)) {
    results = entry->results;
    ++cache->reused;
  } else {
    // Source order is kept, so every tie-break by source index decides as over all inputs.
    results = evaluate(m, voters, params, stats);
    if (entry) {
      *entry = {true, std::move(voters), results};
      ++cache->evaluated;
    }
  }
  for (auto& r : results) {
    r.origin_source = index[static_cast<std::size_t>(r.origin_source)];
    for (auto& s : r.supports) s.source = index[static_cast<std::size_t>(s.source)];
  }
  return results;
}

SceneInstance Recognizer::Impl::build_instance(
    int ism, int result, const std::vector<std::vector<IsmResult>>& results,
    const std::vector<Input>& inputs, const std::vector<scene::ObjectObservation>& observations,
    BuiltInstances& built) const {
  const CompiledIsm& m = isms[ism];
  const IsmResult& r = results[ism][result];
  SceneInstance out;
  out.category = m.name;
  out.confidence = std::min(1.0, r.confidence);
  out.weight = r.weight;
  out.reference_pose = r.reference;
  std::map<MemberKey, int> matched;
  std::vector<char> seen(observations.size());
  auto add = [&](int member, int source, double score) {
    const Input& in = inputs[source];
    if (in.real_index >= 0) {
      const MemberKey& key = m.members[member].key;
      ++matched[key];
      if (!seen[in.real_index]) {
        seen[in.real_index] = 1;
        const auto& obs = observations[in.real_index];
        out.objects.push_back(
            MatchedObject{key, obs.type, obs.instance_id, obs.pose, score, in.real_index});
      }
    } else {
      auto& slot = built[static_cast<std::size_t>(in.ism)][static_cast<std::size_t>(in.result)];
      if (!slot) slot = build_instance(in.ism, in.result, results, inputs, observations, built);
      const SceneInstance& sub = *slot;
      for (const auto& o : sub.objects) {
        ++matched[o.key];
        if (!seen[o.input_index]) {
          seen[o.input_index] = 1;
          out.objects.push_back(o);
        }
      }
      out.sub_instances.push_back(sub);
    }
  };
  add(r.origin_member, r.origin_source, r.origin_weight);
  for (const auto& s : r.supports) add(s.member, s.source, s.score);
  bool complete = true;
  for (const auto& [key, n] : m.leaf_occurrences) {
    const auto it = matched.find(key);
    const int got = it == matched.end() ? 0 : it->second;
    if (got < n) complete = false;
    if (got == 0) out.missing.push_back(key);
  }
  out.complete = complete;
  out.id = instance_value_id(out);
  return out;
}

namespace {
void add_stats(RecognitionStats& into, const RecognitionStats& s) {
  into.votes_cast += s.votes_cast;
  into.bins += s.bins;
  into.origins_evaluated += s.origins_evaluated;
  into.support_tests += s.support_tests;
  into.results += s.results;
  into.most_ism_results = std::max(into.most_ism_results, s.most_ism_results);
}
}  // namespace

Recognizer::Recognizer(IsmTree tree, Compatibility compatibility)
    : impl_(std::make_unique<Impl>(std::move(tree), compatibility)) {}
Recognizer::~Recognizer() = default;
Recognizer::Recognizer(Recognizer&&) noexcept = default;

const IsmTree& Recognizer::tree() const {
  return impl_->tree;
}

bool Recognizer::is_relevant(const std::vector<scene::ObjectObservation>& objects) const {
  for (const auto& m : impl_->isms) {
    for (const auto& o : objects) {
      if (m.members_by_type.count(o.type)) return true;
    }
  }
  return false;
}

std::size_t Recognizer::votes_for(const std::vector<scene::ObjectObservation>& objects) const {
  std::size_t votes = 0;
  for (const auto& m : impl_->isms) votes += votes_to_cast(m, objects);
  return votes;
}

std::vector<SceneInstance> Recognizer::recognize(
    const std::vector<scene::ObjectObservation>& objects, const RecognitionParameters& params,
    RecognitionStats* stats, RecognitionCache* cache) const {
  params.validate();
  RecognitionStats local;
  // Sources in a canonical order (type, id, then pose), so that the result does not depend
  // on the order of the input (§3.8).
  std::vector<std::size_t> order(objects.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const auto& x = objects[a];
    const auto& y = objects[b];
    if (x.type != y.type) return x.type < y.type;
    if (x.instance_id != y.instance_id) return x.instance_id < y.instance_id;
    for (int k = 0; k < 3; ++k) {
      if (x.pose.position[k] != y.pose.position[k]) return x.pose.position[k] < y.pose.position[k];
    }
    return false;
  });
  std::vector<Input> inputs;
  inputs.reserve(objects.size());
  for (std::size_t i : order) {
    const auto& o = objects[i];
    Input in;
    in.type = o.type;
    in.id = o.instance_id;
    in.pose = o.pose;
    in.rotation = o.pose.orientation.toRotationMatrix();
    in.x_axis = o.pose.orientation * Eigen::Vector3d::UnitX();
    // Rotation invariance applies to learned models; imported ones are evaluated as asr-ros does.
    if (impl_->compat == Compatibility::Spec &&
        std::binary_search(params.rotation_invariant_types.begin(),
                           params.rotation_invariant_types.end(), o.type))
      in.symmetry_axis = o.pose.orientation * scene::kSymmetryAxis;
    in.weight = o.weight;
    in.confidence = o.confidence;
    in.real_index = static_cast<int>(i);
    inputs.push_back(std::move(in));
  }
  const auto& isms = impl_->isms;
  std::vector<std::vector<IsmResult>> results(isms.size());
  RecognitionCache::Impl* memo = cache ? cache->impl_.get() : nullptr;
  if (memo) memo->prepare(impl_.get(), isms.size(), params);
  Executor& executor = params.executor ? *params.executor : inline_executor();
  for (std::size_t begin = 0; begin < isms.size();) {
    // The ISMs of one height depend on none of each other: they are evaluated side by side, and
    // their results join the inputs (as virtual objects of their parents) in ISM order after.
    std::size_t end = begin + 1;
    while (end < isms.size() && isms[end].height == isms[begin].height) ++end;
    std::vector<RecognitionStats> level_stats(end - begin);
    const auto evaluate = [&](std::size_t j) {
      stop_if_requested(params.stop);
      results[begin + j] = impl_->evaluate_voters(begin + j, inputs, params, level_stats[j], memo);
    };
    std::size_t level_votes = 0;
    for (std::size_t i = begin; i < end; ++i) level_votes += votes_to_cast(isms[i], inputs);
    if (end - begin > 1 && level_votes >= kMinPooledVotes) {
      executor.run(end - begin, evaluate);
    } else {
      for (std::size_t j = 0; j < end - begin; ++j) evaluate(j);
    }
    for (std::size_t j = 0; j < level_stats.size(); ++j) {
      const auto& st = level_stats[j];
      local.votes_cast += st.votes_cast;
      local.bins += st.bins;
      local.origins_evaluated += st.origins_evaluated;
      local.support_tests += st.support_tests;
      local.results += results[begin + j].size();
      local.most_ism_results = std::max(local.most_ism_results, results[begin + j].size());
    }
    if (local.results > params.max_results) too_many(params, Excess::Results);
    for (std::size_t i = begin; i < end; ++i) {
      if (isms[i].parent < 0) continue;
      for (std::size_t r = 0; r < results[i].size(); ++r) {
        const IsmResult& res = results[i][r];
        Input v;
        v.type = isms[i].name;
        v.pose = res.reference;
        v.rotation = res.reference.orientation.toRotationMatrix();
        v.x_axis = res.reference.orientation * Eigen::Vector3d::UnitX();
        v.weight = res.weight;
        v.confidence = std::min(1.0, res.confidence);
        v.ism = static_cast<int>(i);
        v.result = static_cast<int>(r);
        inputs.push_back(std::move(v));
      }
    }
    begin = end;
  }
  // Instances by confidence; equal confidences by the rank of their origin (source, snapshot
  // index, member, vote), which does not depend on where the bin borders fall.
  const int root = impl_->root;
  const auto& root_results = results[root];
  std::vector<int> ranked(root_results.size());
  for (std::size_t r = 0; r < ranked.size(); ++r) ranked[r] = static_cast<int>(r);
  std::sort(ranked.begin(), ranked.end(), [&](int a, int c) {
    const auto& x = root_results[a];
    const auto& y = root_results[c];
    const double cx = std::min(1.0, x.confidence), cy = std::min(1.0, y.confidence);
    if (cx != cy) return cx > cy;
    return std::tie(x.origin_source, x.origin_snapshot, x.origin_member, x.origin_vote) <
           std::tie(y.origin_source, y.origin_snapshot, y.origin_member, y.origin_vote);
  });
  std::vector<SceneInstance> out;
  Impl::BuiltInstances built(isms.size());
  for (std::size_t i = 0; i < isms.size(); ++i) built[i].resize(results[i].size());
  for (int r : ranked) {
    if (params.max_results_per_category > 0 &&
        out.size() >= static_cast<std::size_t>(params.max_results_per_category))
      break;
    if (std::min(1.0, root_results[r].confidence) < params.min_confidence) continue;
    out.push_back(impl_->build_instance(root, r, results, inputs, objects, built));
  }
  if (stats) add_stats(*stats, local);
  return out;
}

std::vector<SceneInstance> recognize_all(const std::vector<const Recognizer*>& recognizers,
                                         const std::vector<scene::ObjectObservation>& objects,
                                         const RecognitionParameters& params,
                                         RecognitionStats* stats) {
  std::vector<std::vector<SceneInstance>> found(recognizers.size());
  std::vector<RecognitionStats> each(recognizers.size());
  // The heaviest categories are handed out first (the longest tasks start soonest).
  std::vector<std::size_t> votes(recognizers.size()), order(recognizers.size());
  std::size_t total = 0;
  for (std::size_t i = 0; i < recognizers.size(); ++i) {
    votes[i] = recognizers[i]->votes_for(objects);
    total += votes[i];
    order[i] = i;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return votes[a] > votes[b]; });
  Executor& executor =
      params.executor && total >= kMinPooledVotes ? *params.executor : inline_executor();
  executor.run(recognizers.size(), [&](std::size_t t) {
    const std::size_t i = order[t];
    found[i] = recognizers[i]->recognize(objects, params, &each[i]);
  });
  std::vector<SceneInstance> instances;
  for (std::size_t i = 0; i < recognizers.size(); ++i) {
    instances.insert(instances.end(), std::make_move_iterator(found[i].begin()),
                     std::make_move_iterator(found[i].end()));
    if (stats) add_stats(*stats, each[i]);
  }
  std::stable_sort(
      instances.begin(), instances.end(),
      [](const SceneInstance& a, const SceneInstance& b) { return a.confidence > b.confidence; });
  return instances;
}

}  // namespace asr::ism
