#pragma once
// Typed access to JSON fields, shared by the HTTP API (server/) and the robot protocol
// (robot_adapters/): every failure is an InvalidArgument naming the JSON pointer of the field.
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "engine/common/enum_names.hpp"
#include "engine/common/error.hpp"

namespace asr::json_fields {

using json = nlohmann::json;

// "/a" + "b" → "/a/b" with RFC 6901 escaping.
std::string pointer_append(const std::string& base, std::string_view key);
std::string pointer_append(const std::string& base, std::size_t index);

// Typed access; every failure is an InvalidArgument (→ 422) naming the pointer.
const json& require_field(const json& obj, const char* key, const std::string& ptr);
const json* optional_field(const json& obj, const char* key);
void expect_object(const json& v, const std::string& ptr);
// Fields not in `allowed` are an error, so that typos do not pass silently.
// A near miss says which field was probably meant.
void reject_unknown_fields(const json& obj, std::initializer_list<const char*> allowed,
                           const std::string& ptr);
void reject_unknown_fields(const json& obj, const std::vector<std::string_view>& allowed,
                           const std::string& ptr);
std::string as_string(const json& v, const std::string& ptr, std::size_t max_len = 10000);
double as_number(const json& v, const std::string& ptr);
long long as_integer(const json& v, const std::string& ptr, long long min, long long max);
bool as_bool(const json& v, const std::string& ptr);
const json& as_array(const json& v, const std::string& ptr, std::size_t max_len);

// A string that names one value of an enum (its table, engine/common/enum_names.hpp); anything
// else is an InvalidArgument listing the choices.
template <class E, std::size_t N>
E as_enum(const json& v, const std::string& ptr, const EnumNames<E, N>& names) {
  if (const auto e = names.parse(as_string(v, ptr, 100))) return *e;
  throw InvalidArgument(ptr, "must be " + names.choices());
}

// A finite-number JSON value for output (nlohmann would print NaN as null).
json finite_or_null(double v);

}  // namespace asr::json_fields
