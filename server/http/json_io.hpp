#pragma once
// Reading JSON request bodies safely: media type, size and depth checks before parsing, and
// typed field access that names the JSON pointer of every bad field.
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "codec/json_fields.hpp"
#include "server/http/http_server.hpp"

namespace asr::server {

using json = nlohmann::json;

constexpr int kMaxJsonDepth = 64;

// Depth of array/object nesting, scanning the text without parsing (strings are skipped).
// Stops counting once `stop_at` is exceeded.
int json_nesting_depth(std::string_view text, int stop_at);

// Where an element sits in the document being parsed: object keys and array indices from the
// root. `pointer()` spells it as a JSON pointer (RFC 6901).
struct JsonPath {
  std::vector<std::variant<std::string, std::size_t>> steps;
  std::string pointer() const;
};

// Called for each object as soon as its closing brace is parsed, with its path. It may check
// the object (an exception ends the parse there) or take it over: returning false drops the
// object from the document, so a long array of objects never needs to be held as a whole.
using JsonObjectHook = std::function<bool(const JsonPath& path, json& object)>;

// Parses the body of a request that must carry application/json: 415 for another media
// type, 400 for an empty or malformed body or nesting deeper than kMaxJsonDepth.
json parse_json_body(const HttpRequest& req, const JsonObjectHook& on_object = {});
// Same, but an empty body yields an empty object.
json parse_optional_json_body(const HttpRequest& req);

// A JSON answer (invalid UTF-8 replaced), and an empty 204.
HttpResponse json_response(int status, const json& body);
HttpResponse no_content();

using json_fields::as_array;
using json_fields::as_bool;
using json_fields::as_enum;
using json_fields::as_integer;
using json_fields::as_number;
using json_fields::as_string;
using json_fields::expect_object;
using json_fields::finite_or_null;
using json_fields::optional_field;
using json_fields::pointer_append;
using json_fields::reject_unknown_fields;
using json_fields::require_field;

}  // namespace asr::server
