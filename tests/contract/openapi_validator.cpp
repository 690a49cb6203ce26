#include "tests/contract/openapi_validator.hpp"

#include <cmath>
#include <fstream>
#include <regex>
#include <stdexcept>

namespace asr::test {

using json = nlohmann::json;

namespace {

std::vector<std::string> split(const std::string& path) {
  std::vector<std::string> out;
  std::size_t start = 1;
  while (start <= path.size()) {
    auto s = path.find('/', start);
    if (s == std::string::npos) s = path.size();
    out.push_back(path.substr(start, s - start));
    start = s + 1;
  }
  return out;
}

bool template_matches(const std::string& tpl, const std::string& path, int* params) {
  const auto a = split(tpl), b = split(path);
  if (a.size() != b.size()) return false;
  *params = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].size() > 2 && a[i].front() == '{' && a[i].back() == '}') {
      if (b[i].empty()) return false;
      ++*params;
    } else if (a[i] != b[i]) {
      return false;
    }
  }
  return true;
}

std::string media_type(const std::string& ct) {
  std::string mt = ct.substr(0, ct.find(';'));
  while (!mt.empty() && mt.back() == ' ') mt.pop_back();
  return mt;
}

bool is_type(const json& v, const std::string& t) {
  if (t == "null") return v.is_null();
  if (t == "boolean") return v.is_boolean();
  if (t == "object") return v.is_object();
  if (t == "array") return v.is_array();
  if (t == "string") return v.is_string();
  if (t == "number") return v.is_number();
  if (t == "integer") {
    return v.is_number_integer() || (v.is_number_float() && std::isfinite(v.get<double>()) &&
                                     v.get<double>() == std::floor(v.get<double>()));
  }
  return false;
}

const std::set<std::string> kAnnotations = {"description", "example",  "examples",   "title",
                                            "default",     "format",   "deprecated", "readOnly",
                                            "writeOnly",   "$comment", "summary"};

}  // namespace

OpenApiValidator::OpenApiValidator(json spec) : spec_(std::move(spec)) {}

const OpenApiValidator& OpenApiValidator::instance() {
  static const OpenApiValidator v = [] {
    std::ifstream in(ASR_OPENAPI_JSON);
    if (!in) {
      throw std::runtime_error(std::string("cannot read ") + ASR_OPENAPI_JSON +
                               " (make test bundles api_spec/openapi.yaml to it)");
    }
    return OpenApiValidator(json::parse(in));
  }();
  return v;
}

const OpenApiValidator& OpenApiValidator::robot_protocol() {
  static const OpenApiValidator v = [] {
    std::ifstream in(ASR_ROBOT_PROTOCOL_JSON);
    if (!in) {
      throw std::runtime_error(std::string("cannot read ") + ASR_ROBOT_PROTOCOL_JSON +
                               " (make test bundles api_spec/robot-protocol.yaml to it)");
    }
    return OpenApiValidator(json::parse(in));
  }();
  return v;
}

const json& OpenApiValidator::resolve(const json& schema) const {
  const json* s = &schema;
  for (int i = 0; i < 32 && s->is_object() && s->contains("$ref"); ++i) {
    const std::string ref = (*s)["$ref"].get<std::string>();
    if (ref.rfind("#/", 0) != 0) throw std::runtime_error("non-local $ref " + ref);
    s = &spec_.at(json::json_pointer(ref.substr(1)));
  }
  return *s;
}

std::vector<std::string> OpenApiValidator::validate(const json& value, const json& schema) const {
  std::vector<std::string> out;
  validate_into(value, schema, "", out, 0);
  return out;
}

void OpenApiValidator::validate_into(const json& v, const json& schema_in, const std::string& at,
                                     std::vector<std::string>& out, int depth) const {
  if (depth > 64) {
    out.push_back(at + ": schema recursion too deep");
    return;
  }
  const json& s = resolve(schema_in);
  if (s.is_boolean()) {
    if (!s.get<bool>()) out.push_back(at + ": no value allowed");
    return;
  }
  const std::string where = at.empty() ? "/" : at;
  for (auto it = s.begin(); it != s.end(); ++it) {
    const std::string& k = it.key();
    const json& arg = it.value();
    if (kAnnotations.count(k)) continue;
    if (k == "type") {
      bool ok = false;
      if (arg.is_string())
        ok = is_type(v, arg.get<std::string>());
      else
        for (const auto& t : arg) ok = ok || is_type(v, t.get<std::string>());
      if (!ok)
        out.push_back(where + ": expected type " + arg.dump() + ", got " + v.dump().substr(0, 80));
    } else if (k == "properties") {
      if (!v.is_object()) continue;
      for (auto p = arg.begin(); p != arg.end(); ++p) {
        if (v.contains(p.key()))
          validate_into(v[p.key()], p.value(), at + "/" + p.key(), out, depth + 1);
      }
    } else if (k == "required") {
      if (!v.is_object()) continue;
      for (const auto& r : arg) {
        if (!v.contains(r.get<std::string>()))
          out.push_back(where + ": missing required '" + r.get<std::string>() + "'");
      }
    } else if (k == "additionalProperties") {
      if (!v.is_object()) continue;
      const json props = s.value("properties", json::object());
      for (auto p = v.begin(); p != v.end(); ++p) {
        if (props.contains(p.key())) continue;
        if (arg.is_boolean()) {
          if (!arg.get<bool>()) out.push_back(where + ": unexpected property '" + p.key() + "'");
        } else {
          validate_into(p.value(), arg, at + "/" + p.key(), out, depth + 1);
        }
      }
    } else if (k == "items") {
      if (!v.is_array()) continue;
      for (std::size_t i = 0; i < v.size(); ++i)
        validate_into(v[i], arg, at + "/" + std::to_string(i), out, depth + 1);
    } else if (k == "minItems") {
      if (v.is_array() && v.size() < arg.get<std::size_t>())
        out.push_back(where + ": fewer than " + arg.dump() + " items");
    } else if (k == "maxItems") {
      if (v.is_array() && v.size() > arg.get<std::size_t>())
        out.push_back(where + ": more than " + arg.dump() + " items");
    } else if (k == "minLength") {
      if (v.is_string() && v.get<std::string>().size() < arg.get<std::size_t>())
        out.push_back(where + ": string too short");
    } else if (k == "maxLength") {
      if (v.is_string() && v.get<std::string>().size() > arg.get<std::size_t>())
        out.push_back(where + ": string too long");
    } else if (k == "minimum") {
      if (v.is_number() && v.get<double>() < arg.get<double>())
        out.push_back(where + ": below minimum " + arg.dump());
    } else if (k == "maximum") {
      if (v.is_number() && v.get<double>() > arg.get<double>())
        out.push_back(where + ": above maximum " + arg.dump());
    } else if (k == "exclusiveMinimum") {
      if (v.is_number() && v.get<double>() <= arg.get<double>())
        out.push_back(where + ": not above " + arg.dump());
    } else if (k == "exclusiveMaximum") {
      if (v.is_number() && v.get<double>() >= arg.get<double>())
        out.push_back(where + ": not below " + arg.dump());
    } else if (k == "enum") {
      bool ok = false;
      for (const auto& e : arg) ok = ok || e == v;
      if (!ok) out.push_back(where + ": " + v.dump().substr(0, 80) + " not in enum " + arg.dump());
    } else if (k == "const") {
      if (arg != v) out.push_back(where + ": expected const " + arg.dump());
    } else if (k == "pattern") {
      if (v.is_string() &&
          !std::regex_search(v.get<std::string>(),
                             std::regex(arg.get<std::string>(), std::regex::ECMAScript))) {
        out.push_back(where + ": does not match pattern " + arg.dump());
      }
    } else if (k == "allOf") {
      for (const auto& sub : arg) validate_into(v, sub, at, out, depth + 1);
    } else if (k == "anyOf" || k == "oneOf") {
      int matches = 0;
      std::vector<std::string> first_errors;
      for (const auto& sub : arg) {
        std::vector<std::string> errs;
        validate_into(v, sub, at, errs, depth + 1);
        if (errs.empty())
          ++matches;
        else if (first_errors.empty())
          first_errors = errs;
      }
      if (matches == 0) {
        out.push_back(where + ": matches none of " + k +
                      (first_errors.empty() ? "" : " (" + first_errors[0] + ")"));
      } else if (k == "oneOf" && matches > 1) {
        out.push_back(where + ": matches more than one of oneOf");
      }
    } else {
      out.push_back(where + ": validator does not support schema keyword '" + k + "'");
    }
  }
}

const json* OpenApiValidator::operation(const std::string& method, const std::string& path,
                                        std::string* why) const {
  const json* path_item = nullptr;
  int best_params = 1000;
  for (auto it = spec_["paths"].begin(); it != spec_["paths"].end(); ++it) {
    int params = 0;
    if (template_matches(it.key(), path, &params) && params < best_params) {
      best_params = params;
      path_item = &it.value();
    }
  }
  if (!path_item) {
    *why = "path";
    return nullptr;
  }
  std::string m = method;
  for (auto& c : m) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (m == "head") m = "get";
  if (!path_item->contains(m)) {
    *why = "method";
    return nullptr;
  }
  return &(*path_item)[m];
}

std::vector<std::string> OpenApiValidator::check_request(const std::string& method,
                                                         const std::string& path,
                                                         const std::string& content_type,
                                                         const std::string& body) const {
  const std::string label = method + " " + path + " (request)";
  std::string why;
  const json* op = operation(method, path, &why);
  if (!op) return {label + ": " + why + " not in the spec"};
  if (!op->contains("requestBody")) {
    if (!body.empty()) return {label + ": a body where the spec has none"};
    return {};
  }
  const json& rb = resolve((*op)["requestBody"]);
  if (body.empty()) {
    if (rb.value("required", false)) return {label + ": the required body is missing"};
    return {};
  }
  const std::string mt = media_type(content_type);
  if (!rb["content"].contains(mt)) return {label + ": media type '" + mt + "' not documented"};
  json value;
  try {
    value = json::parse(body);
  } catch (const json::parse_error& e) {
    return {label + ": body is not JSON: " + e.what()};
  }
  std::vector<std::string> out;
  for (const auto& e : validate(value, rb["content"][mt]["schema"]))
    out.push_back(label + ": " + e);
  return out;
}

std::vector<std::string> OpenApiValidator::check(const std::string& method, const std::string& path,
                                                 int status, const std::string& content_type,
                                                 const std::string& body) const {
  std::vector<std::string> out;
  const std::string label = method + " " + path + " -> " + std::to_string(status);
  std::string why;
  const json* op = operation(method, path, &why);
  if (!op) {
    if (why == "method" && status == 405) return out;  // the router's, not an operation's
    return {label + ": " + (why == "method" ? "method" : "path") + " not in the spec"};
  }
  const json& responses = (*op)["responses"];
  const std::string code = std::to_string(status);
  const json* resp = nullptr;
  if (responses.contains(code))
    resp = &responses[code];
  else if (responses.contains(code.substr(0, 1) + "XX"))
    resp = &responses[code.substr(0, 1) + "XX"];
  else if (responses.contains("default"))
    resp = &responses["default"];
  if (!resp) return {label + ": status not documented"};
  const json& r = resolve(*resp);
  if (!r.contains("content")) {
    if (!body.empty()) out.push_back(label + ": documented without a body, got one");
    return out;
  }
  const std::string mt = media_type(content_type);
  if (!r["content"].contains(mt)) return {label + ": media type '" + mt + "' not documented"};
  const json& media = r["content"][mt];
  if (mt == "application/json" || mt == "application/problem+json") {
    json value;
    try {
      value = json::parse(body);
    } catch (const json::parse_error& e) {
      return {label + ": body is not JSON: " + e.what()};
    }
    if (media.contains("schema")) {
      for (const auto& e : validate(value, media["schema"])) out.push_back(label + ": " + e);
    }
    if (mt == "application/problem+json" && value.value("status", -1) != status) {
      out.push_back(label + ": problem status field differs from the HTTP status");
    }
  }
  return out;
}

}  // namespace asr::test
