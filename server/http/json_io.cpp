#include "server/http/json_io.hpp"

#include <algorithm>
#include <cctype>
#include <set>

#include <cmath>

#include "engine/common/error.hpp"
#include "server/http/problem.hpp"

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
// A key as '...' if it is short and plain (letters, digits, _ - .), else a placeholder: problem
// details do not echo arbitrary uploaded bytes.
std::string quoted_if_plain(const std::string& key) {
  const bool plain =
      !key.empty() && key.size() <= 64 && std::all_of(key.begin(), key.end(), [](unsigned char c) {
        return std::isalnum(c) || c == '_' || c == '-' || c == '.';
      });
  return plain ? "'" + key + "'" : "(a key of " + std::to_string(key.size()) + " bytes)";
}
}  // namespace

std::string JsonPath::pointer() const {
  std::string out;
  for (const auto& step : steps) {
    out = std::holds_alternative<std::size_t>(step)
              ? pointer_append(out, std::get<std::size_t>(step))
              : pointer_append(out, std::get<std::string>(step));
  }
  return out;
}

namespace {
// Follows the parser through the document: the open containers with their current key or
// index, and the keys each open object has seen (objects must not repeat a key: RFC 8259
// leaves it open, and the last one would win silently).
class ParseWatcher {
 public:
  explicit ParseWatcher(const JsonObjectHook& hook) : hook_(hook) {}

  bool operator()(json::parse_event_t event, json& parsed) {
    using E = json::parse_event_t;
    switch (event) {
      case E::object_start:
      case E::array_start:
        open_.push_back(Open{event == E::array_start, 0, {}, {}});
        return true;
      case E::key:
        note_key(parsed.get<std::string>());
        return true;
      case E::object_end: {
        open_.pop_back();
        const bool keep = !hook_ || hook_(path(), parsed);
        element_done();
        return keep;
      }
      case E::array_end:
        open_.pop_back();
        element_done();
        return true;
      case E::value:
        element_done();
        return true;
    }
    return true;
  }

 private:
  struct Open {
    bool array;
    std::size_t index;
    std::string key;
    std::set<std::string> keys;
  };

  void note_key(const std::string& key) {
    if (!open_.back().keys.insert(key).second)
      throw HttpError(400, "an object repeats the key " + quoted_if_plain(key));
    open_.back().key = key;
  }
  void element_done() {
    if (!open_.empty() && open_.back().array) ++open_.back().index;
  }
  JsonPath path() const {
    JsonPath p;
    p.steps.reserve(open_.size());
    for (const auto& o : open_) {
      if (o.array)
        p.steps.emplace_back(o.index);
      else
        p.steps.emplace_back(o.key);
    }
    return p;
  }

  const JsonObjectHook& hook_;
  std::vector<Open> open_;
};
}  // namespace

json parse_json_body(const HttpRequest& req, const JsonObjectHook& on_object) {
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
  ParseWatcher watcher(on_object);
  const json::parser_callback_t callback =
      [&watcher](int, json::parse_event_t event, json& parsed) { return watcher(event, parsed); };
  // The parser's own messages quote the body; the answer says where, not what.
  try {
    return json::parse(req.body, callback);
  } catch (const json::parse_error& e) {
    throw HttpError(400, "malformed JSON at byte " + std::to_string(e.byte));
  } catch (const json::out_of_range&) {
    // A number literal outside the double range (e.g. 1e999) cannot be represented finitely.
    throw HttpError(400, "malformed JSON: a number is outside the range of a double");
  }
}

json parse_optional_json_body(const HttpRequest& req) {
  if (req.body.find_first_not_of(" \t\r\n") == std::string::npos) return json::object();
  return parse_json_body(req);
}

HttpResponse json_response(int status, const json& body) {
  HttpResponse r;
  r.status = status;
  r.content_type = "application/json";
  // A line of its own: what a terminal prints next starts on the next line.
  r.body = body.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
  return r;
}

HttpResponse no_content() {
  HttpResponse r;
  r.status = 204;
  r.content_type = "application/json";
  return r;
}

}  // namespace asr::server
