#pragma once
// The OpenAPI document this server implements (api_spec/openapi.yaml, embedded at build time).
#include <string_view>

namespace asr::server {
std::string_view openapi_yaml();
}
