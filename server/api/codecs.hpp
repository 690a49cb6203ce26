#pragma once
// JSON ⇄ domain types for the catalog resources. Readers validate and name the JSON pointer
// of every bad field; writers emit canonical values (quaternions with w ≥ 0).
#include <string>
#include <vector>

#include "codec/geometry_json.hpp"
#include "engine/geometry/pose.hpp"
#include "engine/robot/robot_model.hpp"
#include "engine/scene/environment.hpp"
#include "engine/scene/object_type.hpp"
#include "engine/scene/observation.hpp"
#include "server/http/json_io.hpp"
#include "storage/environment_store.hpp"
#include "storage/import/importers.hpp"
#include "storage/scene_store.hpp"

namespace asr::server {

// Array limits of request bodies.
constexpr std::size_t kMaxSnapshots = 100000;
constexpr std::size_t kMaxObjectsPerSnapshot = 1000;
constexpr std::size_t kMaxObservationsPerRequest = 200000;
constexpr std::size_t kMaxLinesOfSight = 10000;
constexpr std::size_t kMaxEnvironmentObjects = 100000;

using json_fields::read_direction;
using json_fields::read_pose;
using json_fields::read_position;
using json_fields::read_robot_configuration;
using json_fields::read_vec3;
using json_fields::write_pose;
using json_fields::write_robot_configuration;
using json_fields::write_vec3;

scene::ObjectObservation read_observation(const json& v, const std::string& ptr);
json write_observation(const scene::ObjectObservation& o);

// Body of POST /v1/scene-categories/{name}/demonstrations: {"snapshots":[{"objects":[...]},
// ...], "source": "..."}. Decoded while it is parsed: each observation is checked and converted
// as soon as its object closes, so the first bad one ends the parse, and memory holds the
// decoded snapshots rather than a document of the whole body.
struct DemonstrationBody {
  std::vector<scene::Snapshot> snapshots;
  std::string source = "api";
};
DemonstrationBody read_demonstration_body(const HttpRequest& req);
json write_snapshots(const std::vector<scene::Snapshot>& s);

// PUT body of /v1/object-types/{type}.
// PUT body: a full replacement; fields it does not name (or gives as null) take their defaults.
scene::ObjectTypeInfo read_object_type(const json& v, const std::string& type);
// PATCH body (JSON merge patch, RFC 7396): the fields it names replace those of `info`, a field
// given as null goes back to its default, the others are kept.
scene::ObjectTypeInfo patch_object_type(const json& v, scene::ObjectTypeInfo info);
json write_object_type(const scene::ObjectTypeInfo& info);

json write_category(const storage::CategorySummary& s);
json write_demonstration(const storage::DemonstrationSummary& s);

// PUT body of /v1/environments/{name}.
scene::Environment read_environment(const json& v, const std::string& name);
json write_environment(const scene::Environment& env, bool with_cells);
json write_environment_summary(const storage::EnvironmentSummary& s);

json write_import_report(const storage::ImportReport& r);

}  // namespace asr::server
