#pragma once
// Checks HTTP responses against api_spec/openapi.yaml (bundled to JSON by redocly at test
// time): the path and method must be documented, the status must be listed, the media type
// must match, and a JSON body must validate against the response schema. The schema subset
// is the one the spec uses; an unsupported keyword is reported as a violation rather than
// ignored, so that the validator never passes a schema it does not understand.
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <tuple>
#include <vector>

namespace asr::test {

class OpenApiValidator {
 public:
  explicit OpenApiValidator(nlohmann::json spec);
  static const OpenApiValidator& instance();        // loads ASR_OPENAPI_JSON once
  static const OpenApiValidator& robot_protocol();  // loads ASR_ROBOT_PROTOCOL_JSON once

  // Violations of the contract by this response (empty = conforms).
  std::vector<std::string> check(const std::string& method, const std::string& path, int status,
                                 const std::string& content_type, const std::string& body) const;
  // Violations by this request body (the operation's requestBody schema; empty = conforms).
  std::vector<std::string> check_request(const std::string& method, const std::string& path,
                                         const std::string& content_type,
                                         const std::string& body) const;
  // Validates a JSON value against a schema (for tests of the validator itself).
  std::vector<std::string> validate(const nlohmann::json& value,
                                    const nlohmann::json& schema) const;

 private:
  void validate_into(const nlohmann::json& v, const nlohmann::json& schema, const std::string& at,
                     std::vector<std::string>& out, int depth) const;
  const nlohmann::json& resolve(const nlohmann::json& schema) const;
  // The operation of (method, path), or nullptr with the reason in `why`.
  const nlohmann::json* operation(const std::string& method, const std::string& path,
                                  std::string* why) const;
  nlohmann::json spec_;
};

}  // namespace asr::test
