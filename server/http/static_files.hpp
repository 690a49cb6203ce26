#pragma once
// The web viewer's files (index.html, scripts, styles, vendor/three.js), read once at start from
// one folder and served at /ui/ with their media type, a strict Content-Security-Policy (nothing
// but this origin) and no caching surprises. Only files found at start are served: a request
// cannot name anything else (no path is ever joined with the request's).
#include <map>
#include <optional>
#include <string>

#include "server/http/http_server.hpp"

namespace asr::server {

class StaticFiles {
 public:
  StaticFiles() = default;
  // The regular files under `root` (up to two levels, each at most 16 MiB); none if it is missing.
  explicit StaticFiles(const std::string& root);

  bool empty() const { return files_.empty(); }
  std::size_t size() const { return files_.size(); }
  // The answer for `relative` ("" = index.html), or nullopt when there is no such file.
  std::optional<HttpResponse> serve(const std::string& relative) const;

 private:
  struct File {
    std::string content_type;
    std::string bytes;
  };
  std::map<std::string, File> files_;
};

// The viewer folder to serve when none is configured: `web` beside the executable, or
// ../share/asr-server/web from it; "" when neither exists.
std::string default_web_root();

}  // namespace asr::server
