// The layers of the house (docs/ARCHITECTURE.md), checked on every #include: dependencies point
// inwards, and the inner layers know nothing of HTTP, JSON or SQL.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Include {
  std::string file;  // relative to the repository
  int line;
  std::string target;  // what is included, as written
};

std::vector<Include> includes_under(const std::string& folder) {
  const fs::path root = ASR_SOURCE_DIR;
  std::vector<Include> out;
  const std::regex directive(R"(^\s*#\s*include\s*[<"]([^>"]+)[>"])");
  for (const auto& e : fs::recursive_directory_iterator(root / folder)) {
    const std::string ext = e.path().extension().string();
    if (!e.is_regular_file() || (ext != ".cpp" && ext != ".hpp" && ext != ".in")) continue;
    std::ifstream in(e.path());
    int n = 0;
    for (std::string l; std::getline(in, l);) {
      ++n;
      std::smatch m;
      if (std::regex_search(l, m, directive))
        out.push_back({fs::relative(e.path(), root).string(), n, m[1]});
    }
  }
  return out;
}

// Every include under `folder` that starts with one of `forbidden`.
std::vector<std::string> violations(const std::string& folder,
                                    const std::vector<std::string>& forbidden) {
  std::vector<std::string> out;
  for (const auto& inc : includes_under(folder)) {
    for (const auto& f : forbidden) {
      if (inc.target.starts_with(f))
        out.push_back(inc.file + ":" + std::to_string(inc.line) + " includes " + inc.target);
    }
  }
  return out;
}

const std::vector<std::string> kTransport = {"boost/",    "nlohmann/", "sqlite3", "pugixml",
                                             "yaml-cpp/", "CLI/",      "openssl/"};

std::vector<std::string> plus(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace

TEST_CASE("engine/ includes only itself, the standard library and Eigen", "[repository][layers]") {
  const auto bad = violations(
      "engine", plus({"storage/", "robot_adapters/", "server/", "codec/", "tests/"}, kTransport));
  for (const auto& v : bad) UNSCOPED_INFO(v);
  CHECK(bad.empty());
  // and nothing else outside the standard library and Eigen
  for (const auto& inc : includes_under("engine")) {
    INFO(inc.file << ":" << inc.line << " " << inc.target);
    const bool own = inc.target.starts_with("engine/");
    const bool eigen = inc.target.starts_with("Eigen/");
    const bool standard =
        inc.target.find('/') == std::string::npos && inc.target.find('.') == std::string::npos;
    CHECK((own || eigen || standard));
  }
}

TEST_CASE("the neutral codec library knows no HTTP, SQL or robot adapter", "[repository][layers]") {
  const auto bad =
      violations("codec", {"server/", "storage/", "robot_adapters/", "boost/", "sqlite3"});
  for (const auto& v : bad) UNSCOPED_INFO(v);
  CHECK(bad.empty());
}

TEST_CASE("storage/ knows no HTTP, JSON API or robot adapter", "[repository][layers]") {
  const auto bad = violations("storage", {"server/", "robot_adapters/", "boost/", "codec/"});
  for (const auto& v : bad) UNSCOPED_INFO(v);
  CHECK(bad.empty());
}

TEST_CASE("robot_adapters/ know no server and no storage", "[repository][layers]") {
  const auto bad = violations("robot_adapters", {"server/", "storage/", "sqlite3"});
  for (const auto& v : bad) UNSCOPED_INFO(v);
  CHECK(bad.empty());
}

TEST_CASE("server/http/ is generic transport: it knows no API, service or engine",
          "[repository][layers]") {
  const auto bad = violations("server/http", {"server/api/", "server/service/", "server/sim/",
                                              "server/cli/", "engine/search/", "storage/"});
  for (const auto& v : bad) UNSCOPED_INFO(v);
  CHECK(bad.empty());
}

TEST_CASE("server/service/ is reached from the API, never the other way round",
          "[repository][layers]") {
  const auto bad = violations(
      "server/service", {"server/cli/", "server/sim/", "server/api/", "server/http/", "boost/"});
  for (const auto& v : bad) UNSCOPED_INFO(v);
  CHECK(bad.empty());
  // The back-arrow into the application object is gone for good.
  for (const auto& inc : includes_under("server/service"))
    CHECK(inc.target != "server/api/app.hpp");
}

TEST_CASE("the session service speaks types: its files include no JSON and no JSON codec",
          "[repository][layers]") {
  // Specs, views and records are structs (server/service/session_types.hpp); the API's codecs
  // write them, the database's record included (injected as a SessionCodec).
  int files = 0;
  for (const auto& inc : includes_under("server/service")) {
    if (!inc.file.starts_with("server/service/session_")) continue;
    ++files;
    INFO(inc.file << ":" << inc.line << " includes " << inc.target);
    CHECK_FALSE(inc.target.starts_with("nlohmann/"));
    CHECK((!inc.target.starts_with("codec/") || inc.target == "codec/timestamp.hpp"));
  }
  CHECK(files > 10);  // the check sees the session files
}

TEST_CASE("server/ is in rooms: no source file lies in server/ itself", "[repository][layers]") {
  const fs::path root = ASR_SOURCE_DIR;
  for (const auto& e : fs::directory_iterator(root / "server")) {
    INFO(e.path().string());
    CHECK(e.is_directory());
  }
}
