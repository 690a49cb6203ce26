#pragma once
// The fields of a JSON object that maps onto a C++ struct, each declared once: its key, its kind
// and range, and where it lives in the struct. The table reads an object (unknown fields are an
// error naming the closest known one, bad values an InvalidArgument naming the pointer) and
// writes one, so that a codec's reader, writer and list of allowed fields cannot drift apart.
//
//   const FieldTable<Params> kTable = FieldTable<Params>()
//       .number("alpha", [](auto& p) -> auto& { return p.cost.alpha; })
//       .integer("skips", [](auto& p) -> auto& { return p.skips; }, 0, 100000);
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "codec/json_fields.hpp"
#include "engine/common/enum_names.hpp"
#include "engine/geometry/pose.hpp"

namespace asr::json_fields {

template <class T>
class FieldTable {
 public:
  // `at` is a generic lambda `[](auto& s) -> auto& { return s.member; }`: it reaches the field
  // in a T and in a const T alike.
  template <class At>
  FieldTable&& number(const char* key, At at) && {
    return add(
        key, [at](const json& v, const std::string& p, T& s) { at(s) = as_number(v, p); },
        [at](const T& s) { return json(at(s)); });
  }
  // An angle the JSON gives in degrees and the struct holds in radians.
  template <class At>
  FieldTable&& angle(const char* key, At at) && {
    return add(
        key,
        [at](const json& v, const std::string& p, T& s) {
          at(s) = geometry::deg_to_rad(as_number(v, p));
        },
        [at](const T& s) { return json(geometry::rad_to_deg(at(s))); });
  }
  template <class At>
  FieldTable&& integer(const char* key, At at, long long min, long long max) && {
    return add(
        key,
        [at, min, max](const json& v, const std::string& p, T& s) {
          using V = std::decay_t<decltype(at(s))>;
          at(s) = static_cast<V>(as_integer(v, p, min, max));
        },
        [at](const T& s) { return json(at(s)); });
  }
  template <class At>
  FieldTable&& boolean(const char* key, At at) && {
    return add(
        key, [at](const json& v, const std::string& p, T& s) { at(s) = as_bool(v, p); },
        [at](const T& s) { return json(at(s)); });
  }
  template <class At>
  FieldTable&& text(const char* key, At at, std::size_t max_len) && {
    return add(
        key,
        [at, max_len](const json& v, const std::string& p, T& s) {
          at(s) = as_string(v, p, max_len);
        },
        [at](const T& s) { return json(at(s)); });
  }
  template <class At, class E, std::size_t N>
  FieldTable&& choice(const char* key, At at, const EnumNames<E, N>& names) && {
    return add(
        key,
        [at, &names](const json& v, const std::string& p, T& s) { at(s) = as_enum(v, p, names); },
        [at, &names](const T& s) { return json(std::string(names.name(at(s)))); });
  }
  // A key the reader takes but that maps onto nothing here (read elsewhere).
  FieldTable&& also(const char* key) && {
    extra_.push_back(key);
    return std::move(*this);
  }

  // Reads the fields `obj` has (at pointer `ptr`) into `out`; the others keep their value.
  void read(const json& obj, const std::string& ptr, T& out) const {
    reject_unknown_fields(obj, keys(), ptr);
    for (const auto& f : fields_) {
      if (const auto* v = optional_field(obj, f.key)) f.read(*v, pointer_append(ptr, f.key), out);
    }
  }
  // Every field of `in`.
  json write(const T& in) const {
    json out = json::object();
    for (const auto& f : fields_) out[f.key] = f.write(in);
    return out;
  }
  std::vector<std::string_view> keys() const {
    std::vector<std::string_view> k(extra_.begin(), extra_.end());
    for (const auto& f : fields_) k.push_back(f.key);
    return k;
  }

 private:
  struct Field {
    const char* key;
    std::function<void(const json&, const std::string&, T&)> read;
    std::function<json(const T&)> write;
  };
  template <class R, class W>
  FieldTable&& add(const char* key, R read, W write) {
    fields_.push_back({key, std::move(read), std::move(write)});
    return std::move(*this);
  }
  std::vector<Field> fields_;
  std::vector<const char*> extra_;
};

}  // namespace asr::json_fields
