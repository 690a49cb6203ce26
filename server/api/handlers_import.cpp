// POST /v1/imports: an asr-ros SQLite database, a world or bounding-box XML, or a .nv.txt
// lines-of-sight file as the request body. One transaction per import.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "engine/common/error.hpp"
#include "server/api/app.hpp"
#include "server/api/codecs.hpp"
#include "server/http/problem.hpp"
#include "server/http/query.hpp"
#include "storage/import/importers.hpp"

namespace asr::server {

namespace {

std::string media_type(const HttpRequest& req) {
  std::string mt = req.header("content-type");
  mt = mt.substr(0, mt.find(';'));
  while (!mt.empty() && mt.back() == ' ') mt.pop_back();
  for (auto& ch : mt) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return mt;
}

// A private temporary file holding the body in the server's import folder, removed when this
// goes out of scope (and, after a crash, when the server starts again).
class TempFile {
 public:
  TempFile(const std::string& dir, const std::string& data) {
    std::string tmpl = (std::filesystem::path(dir) / "asr-import-XXXXXX").string();
    const int fd = ::mkstemp(tmpl.data());
    if (fd < 0) throw std::runtime_error("cannot create a temporary file");
    path_ = tmpl;
    std::size_t off = 0;
    while (off < data.size()) {
      const auto n = ::write(fd, data.data() + off, data.size() - off);
      if (n <= 0) {
        ::close(fd);
        throw std::runtime_error("cannot write a temporary file");
      }
      off += static_cast<std::size_t>(n);
    }
    ::close(fd);
  }
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

HttpResponse import_body(App& app, const HttpRequest& req) {
  const std::string mt = media_type(req);
  static const char* kAccepted[] = {"application/vnd.sqlite3",
                                    "application/x-sqlite3",
                                    "application/octet-stream",
                                    "application/xml",
                                    "text/xml",
                                    "text/plain"};
  bool accepted = false;
  for (const char* a : kAccepted) accepted = accepted || mt == a;
  if (!accepted) {
    throw HttpError(415,
                    "send the file as application/vnd.sqlite3 (asr-ros database), "
                    "application/xml (world or bounding boxes) or text/plain (.nv.txt); got '" +
                        mt + "'");
  }
  if (req.body.empty()) throw InvalidArgument("/", "the import file is empty");
  storage::ImportOptions options;
  options.replace = query_flag(req, "replace", false);
  options.stop = req.stop;
  if (const auto* e = req.query_param("environment")) options.environment = *e;
  if (const auto* o = req.query_param("offset"))
    options.offset = storage::parse_offset(*o, "offset");

  std::string kind;
  if (mt == "text/plain") {
    kind = "lines_of_sight";
  } else {
    kind = storage::detect_import_kind("", std::string_view(req.body).substr(0, 4096));
  }
  const bool xml_type = mt == "application/xml" || mt == "text/xml";
  if ((kind == "world" || kind == "bounding_boxes") != xml_type &&
      mt != "application/octet-stream") {
    throw InvalidArgument("/", "the body does not match its content type '" + mt + "'");
  }
  auto c = app.db().acquire();
  storage::ImportReport report;
  if (kind == "asr_ros_database") {
    TempFile file(app.import_dir(), req.body);
    report = storage::import_asr_ros_database(*c, file.path(), options);
  } else if (kind == "world") {
    if (options.environment.empty()) {
      throw InvalidArgument("environment", "required query parameter for world files");
    }
    report = storage::import_world_xml(*c, req.body, options.environment, options.offset);
  } else if (kind == "bounding_boxes") {
    report = storage::import_bounding_boxes_xml(*c, req.body);
  } else if (kind == "lines_of_sight") {
    const auto* type = req.query_param("type");
    if (!type) throw InvalidArgument("type", "required query parameter for lines of sight");
    report = storage::import_lines_of_sight(*c, *type, req.body,
                                            query_flag(req, "rotation_invariant", false));
  } else {
    throw InvalidArgument("/",
                          "unknown import format: expected an asr-ros SQLite database, a "
                          "world or bounding-box XML, or a .nv.txt lines-of-sight file");
  }
  const bool created_any =
      !report.categories.empty() || !report.object_types.empty() || !report.environments.empty();
  auto res = json_response(created_any ? 201 : 200, write_import_report(report));
  if (created_any) {  // the first resource it created
    const std::string location =
        !report.categories.empty() ? "/v1/scene-categories/" + percent_encode(report.categories[0])
        : !report.environments.empty()
            ? "/v1/environments/" + percent_encode(report.environments[0])
            : "/v1/object-types/" + percent_encode(report.object_types[0]);
    res.headers.emplace_back("Location", location);
  }
  return res;
}

}  // namespace

void register_import_routes(App& app) {
  app.router().add(
      "POST", "/v1/imports",
      [&app](const HttpRequest& req, const PathParams&) { return import_body(app, req); },
      kImportBodyLimit);
  app.router()
      .route("POST", "/v1/imports")
      .with_query({"replace", "environment", "offset", "type", "rotation_invariant"});
}

}  // namespace asr::server
