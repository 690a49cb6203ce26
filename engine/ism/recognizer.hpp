#pragma once
// Passive scene recognition with ISM trees (ALGORITHMS.md §3; seed §4.2): every observed
// object votes for the reference poses of the ISMs it is a member of; a sparse hash grid over
// positions groups the voted poses; each bin's best origin, supported by back-projection of the
// other votes within the bin diagonal, becomes a result; results of sub-ISMs are virtual
// objects of their parents, evaluated children first.
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "engine/common/executor.hpp"
#include "engine/geometry/pose.hpp"
#include "engine/ism/ism_model.hpp"
#include "engine/scene/object_type.hpp"
#include "engine/scene/observation.hpp"

namespace asr::ism {

enum class Rater { Simple, Apo };

// Which of a bin's equally rated origins becomes its result (ALGORITHMS.md §3.3): the first in
// origin order, or the last. Equal confidences, but different reference poses, so a parent ISM
// may rate the two differently: Last is for tests that show a confidence hinging on such a tie
// (where asr-ros, whose order among equal weights is that of an unstable sort, may differ).
enum class TieBreak { First, Last };

// How the back-projection compares orientations and orders origins.
//  - Spec: ALGORITHMS.md §3.3 — ang(q_s, q̂) < α (the full rotation angle), neighbourhood
//    |p_u − p_O| ≤ ρ, origins by weight, source, snapshot index.
//  - AsrRos: as the original asr-ros library computes it, for models imported from asr-ros
//    databases: the angle between the rotated x axes R(q_s)e_x and R(q̂)e_x, a strict
//    neighbourhood |p_u − p_O| < ρ, origins grouped by member key first.
enum class Compatibility { Spec, AsrRos };

// The smallest bin size accepted: below it (far below the detectors' noise) almost every vote
// becomes a result of its own and the work grows without bound (docs/SECURITY.md).
constexpr double kMinBinSizeM = 0.01;
constexpr double kMaxBinSizeM = 10.0;
constexpr double kDefaultBinSizeM = 0.10;

struct RecognitionParameters {
  double bin_size_m = kDefaultBinSizeM;
  double max_projection_angle_deg = 30.0;
  Rater rater = Rater::Apo;
  int max_results_per_category = 0;  // 0 = all instances
  // Bounds of the work of one tree: at most this many results over all its ISMs (instances and
  // sub-instances, which vote again as the virtual objects of their parents) and this many
  // votes in one ISM; beyond them recognize() throws InvalidArgument (a bin size or input that
  // makes the work explode). The bundled story_1 snapshot needs ~900 results and ~20,000 votes
  // per ISM, 1000 objects (the request limit) ~5,400 and ~300,000.
  std::size_t max_results = 20000;
  std::size_t max_votes = 1000000;
  // At most this many groups of votes kept by the origin clusters of one bin (16 bytes each);
  // beyond it the clusters forget what they found and find it again when asked. Bounds the
  // memory, not the result (tests set it tiny).
  std::size_t max_kept_groups = std::size_t{1} << 20;
  double min_confidence = 0.0;  // acceptance threshold ε (0 returns every instance)
  // Types symmetric about their y axis (scene::kSymmetryAxis), sorted: for learned models the
  // back-projection compares only their axis, so a match holds at any rotation about it.
  std::vector<std::string> rotation_invariant_types;
  // Brute force, for tests and benchmarks: every voted pose is checked against every other
  // (no accumulator neighbourhood, no bounds, no skipping). Gives the same instances.
  bool exhaustive = false;
  TieBreak tie_break = TieBreak::First;
  std::stop_token stop;  // recognize() throws Cancelled once it is requested
  // Where the ISMs of one height are evaluated side by side (inline when null); the result does
  // not depend on it.
  Executor* executor = nullptr;

  // Throws InvalidArgument naming the bad field.
  void validate() const;
};

struct MatchedObject {
  MemberKey key;     // the leaf member it was matched as
  std::string type;  // the observation's type and id (the id may be more specific than the key's)
  std::string instance_id;
  geometry::Pose pose;
  double score = 0.0;    // rater score (the origin counts its weight)
  int input_index = -1;  // index into the recognize() input
};

struct SceneInstance {
  // Value id (ALGORITHMS.md §5.3): a hash of the category, the reference pose rounded to 1e-4
  // (canonical quaternion) and the sorted matched leaf keys with their rounded poses. Equal
  // instances from different recognitions have equal ids.
  std::string id;
  std::string category;     // for sub-instances: the sub-ISM's name
  double confidence = 0.0;  // in [0, 1]
  double weight = 0.0;      // unnormalised W = c·E
  geometry::Pose reference_pose;
  std::vector<MatchedObject> objects;  // the real objects matched, over the whole subtree
  std::vector<MemberKey> missing;      // leaf keys of the (sub)tree not matched
  bool complete = false;               // every leaf occurrence matched
  std::vector<SceneInstance> sub_instances;
};

struct RecognitionStats {
  std::size_t votes_cast = 0;
  std::size_t bins = 0;
  std::size_t origins_evaluated = 0;
  std::size_t support_tests = 0;
  std::size_t results = 0;           // results of all ISMs (instances and sub-instances)
  std::size_t most_ism_results = 0;  // the most results one ISM had
};

// Results of earlier recognitions with one recognizer, for a caller whose objects grow a few at
// a time (a session): an ISM whose inputs — the objects of its member types and its children's
// results — equal last time's is not evaluated again, its results are taken over. The answer
// is the same as without the cache. Not thread-safe; one per caller and recognizer.
class RecognitionCache {
 public:
  RecognitionCache();
  ~RecognitionCache();
  RecognitionCache(RecognitionCache&&) noexcept;
  RecognitionCache& operator=(RecognitionCache&&) noexcept;
  // ISM evaluations taken over from the cache, and those computed, over all calls.
  std::size_t reused() const;
  std::size_t evaluated() const;

 private:
  friend class Recognizer;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A compiled ISM tree (flat vote arrays, evaluation order). Immutable and thread-safe after
// construction.
// The value id of an instance from its parts (used by the recognizer; exposed for tests).
std::string instance_value_id(const SceneInstance& instance);

class Recognizer {
 public:
  // Throws InvalidArgument if the tree is invalid (validate_tree).
  explicit Recognizer(IsmTree tree, Compatibility compatibility = Compatibility::Spec);
  ~Recognizer();
  Recognizer(Recognizer&&) noexcept;
  Recognizer(const Recognizer&) = delete;
  Recognizer& operator=(const Recognizer&) = delete;

  const IsmTree& tree() const;
  // True if some member of the tree has the type of one of the objects.
  bool is_relevant(const std::vector<scene::ObjectObservation>& objects) const;
  // The votes the objects cast in the ISMs of the tree (those of sub-ISM results left out): how
  // much work a recognition of them is, at least.
  std::size_t votes_for(const std::vector<scene::ObjectObservation>& objects) const;

  // Instances of this category, by confidence descending (then reference position).
  // With a cache, ISMs whose inputs did not change since its last call are not evaluated again.
  std::vector<SceneInstance> recognize(const std::vector<scene::ObjectObservation>& objects,
                                       const RecognitionParameters& params,
                                       RecognitionStats* stats = nullptr,
                                       RecognitionCache* cache = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The instances of several categories: each recognizer's recognize() as a task of
// params.executor (side by side when their votes_for add up to enough work to share; inline when
// null), their instances joined in the order of `recognizers` and then sorted by confidence
// (stable), their statistics summed. The result does not depend on the executor.
std::vector<SceneInstance> recognize_all(const std::vector<const Recognizer*>& recognizers,
                                         const std::vector<scene::ObjectObservation>& objects,
                                         const RecognitionParameters& params,
                                         RecognitionStats* stats = nullptr);

}  // namespace asr::ism
