// libFuzzer: bodies for the JSON endpoints through the whole application (routing, the JSON
// decoders, validation, the engine) on a real SQLite file. The first byte picks the route. Any
// 5xx, escaping exception or sanitizer report is a finding.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "server/api/app.hpp"

namespace {

struct Target {
  const char* method;
  const char* path;
};
constexpr Target kTargets[] = {
    {"POST", "/v1/recognize"},
    {"POST", "/v1/predict"},
    {"POST", "/v1/next-best-view"},
    {"POST", "/v1/next-best-view/invalidate"},
    {"POST", "/v1/sessions"},
    {"POST", "/v1/scene-categories"},
    {"PUT", "/v1/object-types/Cup"},
    {"PATCH", "/v1/object-types/Cup"},
    {"PUT", "/v1/environments/room"},
    {"POST", "/v1/scene-categories/c/demonstrations"},
    {"POST", "/v1/scene-categories/c/model"},
};

asr::server::App& app() {
  static const std::string path = (std::filesystem::temp_directory_path() /
                                   ("asr-fuzz-" + std::to_string(::getpid()) + ".sqlite"))
                                      .string();
  static asr::storage::Database db(path);
  static asr::server::App instance(db);
  static const bool seeded = [] {
    asr::server::HttpRequest r;
    r.method = "POST";
    r.path = r.target = "/v1/scene-categories";
    r.headers["content-type"] = "application/json";
    r.body = R"({"name":"c"})";
    instance.handle(r);
    return true;
  }();
  (void)seeded;
  return instance;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const Target& t = kTargets[data[0] % (sizeof kTargets / sizeof kTargets[0])];
  asr::server::HttpRequest req;
  req.method = t.method;
  req.path = req.target = t.path;
  req.headers["content-type"] =
      req.method == std::string("PATCH") ? "application/merge-patch+json" : "application/json";
  req.body.assign(reinterpret_cast<const char*>(data) + 1, size - 1);
  req.deadline = std::chrono::milliseconds(2000);
  const auto res = app().handle(req);
  if (res.status >= 500 && res.status != 503) std::abort();  // 503: stopped by its deadline
  return 0;
}
