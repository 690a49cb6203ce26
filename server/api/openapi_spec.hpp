#pragma once
// The OpenAPI documents this server implements (api_spec/openapi.yaml) and speaks to robots
// (api_spec/robot-protocol.yaml, referenced by the first), embedded at build time.
#include <string_view>

namespace asr::server {
std::string_view openapi_yaml();
std::string_view robot_protocol_yaml();
}  // namespace asr::server
