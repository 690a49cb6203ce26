#include "server/json_io.hpp"

#include <cmath>

#include "engine/common/error.hpp"
#include "server/problem.hpp"

namespace asr::server {

int json_nesting_depth(std::string_view t, int stop_at) {
  int depth = 0, max_depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const char c = t[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"')
      in_string = true;
    else if (c == '[' || c == '{') {
      if (++depth > max_depth) {
        max_depth = depth;
        if (max_depth > stop_at) return max_depth;
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return max_depth;
}

namespace {
bool is_json_media_type(const std::string& content_type) {
  std::string mt = content_type.substr(0, content_type.find(';'));
  while (!mt.empty() && mt.back() == ' ') mt.pop_back();
  for (auto& ch : mt) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return mt == "application/json" || (mt.starts_with("application/") && mt.ends_with("+json"));
}
}  // namespace

json parse_json_body(const HttpRequest& req) {
  if (!is_json_media_type(req.header("content-type"))) {
    throw HttpError(415,
                    "the body must be application/json (got '" + req.header("content-type") + "')");
  }
  if (req.body.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw HttpError(400, "the request body is empty; a JSON document is required");
  }
  if (json_nesting_depth(req.body, kMaxJsonDepth) > kMaxJsonDepth) {
    throw HttpError(400, "JSON nesting is deeper than " + std::to_string(kMaxJsonDepth));
  }
  try {
    return json::parse(req.body);
  } catch (const json::parse_error& e) {
    throw HttpError(400, std::string("malformed JSON: ") + e.what());
  } catch (const json::out_of_range& e) {
    // A number literal outside the double range (e.g. 1e999) cannot be represented finitely.
    throw HttpError(400, std::string("malformed JSON: ") + e.what());
  }
}

json parse_optional_json_body(const HttpRequest& req) {
  if (req.body.find_first_not_of(" \t\r\n") == std::string::npos) return json::object();
  return parse_json_body(req);
}

}  // namespace asr::server
