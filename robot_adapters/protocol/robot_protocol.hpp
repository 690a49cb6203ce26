#pragma once
// The JSON bodies of the robot protocol (api_spec/robot-protocol.yaml): what a robot-side
// bridge serves and the server's adapters send and read. Readers throw InvalidArgument naming
// the JSON pointer of a bad field; writers emit what the readers accept.
#include <string>
#include <vector>

#include "codec/geometry_json.hpp"
#include "engine/search/robot_port.hpp"

namespace asr::robot_protocol {

using json = nlohmann::json;

constexpr int kVersion = 1;
constexpr std::size_t kMaxTypes = 1000;
constexpr std::size_t kMaxDetections = 10000;
// Problem types of the protocol's error answers.
constexpr const char* kUnreachable = "urn:asr:robot:unreachable";
constexpr const char* kDetectorFailure = "urn:asr:robot:detector-failure";

// GET /capabilities
json write_capabilities(const search::RobotCapabilities& c);
search::RobotCapabilities read_capabilities(const json& v);

// GET /state: the configuration, and (informative) the view and camera poses it gives.
json write_state(const search::RobotState& s, const robot::RobotDescription& robot,
                 const std::string& timestamp);
robot::RobotConfiguration read_state(const json& v);

// POST /move request {"goal": configuration} and its answer (also the fields of the 422
// problem for an unreachable goal, and of an external robot's move result).
json write_move_request(const robot::RobotConfiguration& goal);
robot::RobotConfiguration read_move_request(const json& v);
json write_move_result(const search::MoveResult& m);
search::MoveResult read_move_result(const json& v, const std::string& ptr = "");

// POST /detect request {"types": [...]} and its answer.
json write_detect_request(const std::vector<std::string>& types);
std::vector<std::string> read_detect_request(const json& v);
json write_detection_result(const search::DetectionResult& d);
search::DetectionResult read_detection_result(const json& v, const std::string& ptr = "");

}  // namespace asr::robot_protocol
