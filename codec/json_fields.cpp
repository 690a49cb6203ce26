#include "codec/json_fields.hpp"

#include <algorithm>
#include <vector>

#include "codec/did_you_mean.hpp"

#include <cmath>

#include "engine/common/error.hpp"

namespace asr::json_fields {

std::string pointer_append(const std::string& base, std::string_view key) {
  std::string out = base + "/";
  for (char c : key) {
    if (c == '~')
      out += "~0";
    else if (c == '/')
      out += "~1";
    else
      out += c;
  }
  return out;
}

std::string pointer_append(const std::string& base, std::size_t index) {
  return base + "/" + std::to_string(index);
}

const json& require_field(const json& obj, const char* key, const std::string& ptr) {
  expect_object(obj, ptr);
  auto it = obj.find(key);
  if (it == obj.end()) throw InvalidArgument(pointer_append(ptr, key), "required field is missing");
  return *it;
}

const json* optional_field(const json& obj, const char* key) {
  if (!obj.is_object()) return nullptr;
  auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) return nullptr;
  return &*it;
}

void expect_object(const json& v, const std::string& ptr) {
  if (!v.is_object()) throw InvalidArgument(ptr.empty() ? "/" : ptr, "must be an object");
}

void reject_unknown_fields(const json& obj, const std::vector<std::string_view>& allowed,
                           const std::string& ptr) {
  expect_object(obj, ptr);
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end()) continue;
    std::string message = "unknown field";
    const std::vector<std::string> names(allowed.begin(), allowed.end());
    if (auto near = codec::closest_name(it.key(), names))
      message += " (did you mean '" + *near + "'?)";
    throw InvalidArgument(pointer_append(ptr, it.key()), message);
  }
}

void reject_unknown_fields(const json& obj, std::initializer_list<const char*> allowed,
                           const std::string& ptr) {
  reject_unknown_fields(obj, std::vector<std::string_view>(allowed.begin(), allowed.end()), ptr);
}

std::string as_string(const json& v, const std::string& ptr, std::size_t max_len) {
  if (!v.is_string()) throw InvalidArgument(ptr, "must be a string");
  const auto& s = v.get_ref<const std::string&>();
  if (s.size() > max_len) {
    throw InvalidArgument(ptr, "must be at most " + std::to_string(max_len) + " characters");
  }
  return s;
}

double as_number(const json& v, const std::string& ptr) {
  if (!v.is_number()) throw InvalidArgument(ptr, "must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InvalidArgument(ptr, "must be a finite number");
  return d;
}

long long as_integer(const json& v, const std::string& ptr, long long min, long long max) {
  if (v.is_number_integer()) {
    const long long n = v.get<long long>();
    if (v.is_number_unsigned() &&
        v.get<unsigned long long>() > static_cast<unsigned long long>(max)) {
      throw InvalidArgument(ptr, "must be at most " + std::to_string(max));
    }
    if (n < min || n > max) {
      throw InvalidArgument(ptr, "must be in " + std::to_string(min) + "…" + std::to_string(max));
    }
    return n;
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && d >= static_cast<double>(min) &&
        d <= static_cast<double>(max)) {
      return static_cast<long long>(d);
    }
  }
  throw InvalidArgument(ptr,
                        "must be an integer in " + std::to_string(min) + "…" + std::to_string(max));
}

bool as_bool(const json& v, const std::string& ptr) {
  if (!v.is_boolean()) throw InvalidArgument(ptr, "must be true or false");
  return v.get<bool>();
}

const json& as_array(const json& v, const std::string& ptr, std::size_t max_len) {
  if (!v.is_array()) throw InvalidArgument(ptr, "must be an array");
  if (v.size() > max_len) {
    throw InvalidArgument(ptr, "must hold at most " + std::to_string(max_len) + " elements");
  }
  return v;
}

json finite_or_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

}  // namespace asr::json_fields
