// A clone of the repository alone is complete: no file refers to a folder beside it.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

// Folders that are not part of the repository's content (build output, installed tools).
bool skipped_folder(const fs::path& p) {
  const std::string name = p.filename().string();
  return name == ".git" || name == "node_modules" || name.starts_with("build");
}

// Text files under `root` (files holding a NUL byte in their first 8 KB count as binary).
std::vector<fs::path> text_files(const fs::path& root) {
  std::vector<fs::path> out;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    if (it->is_directory() && skipped_folder(it->path())) {
      it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file()) continue;
    std::ifstream in(it->path(), std::ios::binary);
    std::string head(8192, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    if (head.find('\0') == std::string::npos) out.push_back(it->path());
  }
  return out;
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("no file of the repository refers to the shared folder beside it", "[repository]") {
  // Built at run time so that this file does not match itself.
  const std::string needle = std::string("..") + "/shared";
  const auto files = text_files(ASR_SOURCE_DIR);
  REQUIRE(files.size() > 50);  // the walk saw the sources, tests and scripts
  std::vector<std::string> offenders;
  for (const auto& f : files) {
    if (read_all(f).find(needle) != std::string::npos)
      offenders.push_back(fs::relative(f, ASR_SOURCE_DIR).string());
  }
  INFO("files naming " << needle << ": " << Catch::Detail::stringify(offenders));
  CHECK(offenders.empty());
}

TEST_CASE("the data the tests read is in the repository, each folder with its license",
          "[repository]") {
  const fs::path data = fs::path(ASR_SOURCE_DIR) / "data";
  for (const char* folder : {"asr-ros", "asr-ros-objects"}) {
    INFO(folder);
    CHECK(fs::is_regular_file(data / folder / "LICENSE"));
  }
  CHECK(read_all(data / "asr-ros-objects" / "LICENSE").find("GNU General Public License") !=
        std::string::npos);
  CHECK(fs::is_regular_file(data / "asr-ros-objects" / "NOTICE.md"));
  CHECK(fs::is_regular_file(data / "asr-ros" / "recordings" / "legacy" / "levels.sqlite"));
}

TEST_CASE(
    "the Dockerfile: pinned base, a user, entrypoint, healthcheck, volume, every source "
    "folder of the build is copied, .dockerignore keeps the image lean",
    "[repository][docker]") {
  const fs::path root = ASR_SOURCE_DIR;
  const std::string docker = read_all(root / "Dockerfile");
  auto has_line = [&](const std::string& start) {
    std::size_t p = 0;
    while ((p = docker.find(start, p)) != std::string::npos) {
      if (p == 0 || docker[p - 1] == '\n') return true;
      ++p;
    }
    return false;
  };
  CHECK(has_line("ARG BASE=debian:12."));  // an exact point release, not a moving tag
  CHECK(docker.find("ARG BASE=debian:12-") == std::string::npos);
  CHECK(has_line("USER asr"));
  CHECK(has_line("ENTRYPOINT [\"asr-server\"]"));
  CHECK(has_line("CMD [\"serve\", \"--host\", \"0.0.0.0\"]"));
  CHECK(has_line("HEALTHCHECK "));
  CHECK(docker.find("CMD [\"asr-server\", \"healthcheck\"]") != std::string::npos);
  CHECK(has_line("VOLUME /var/lib/asr"));
  CHECK(has_line("STOPSIGNAL SIGTERM"));
  CHECK(has_line("EXPOSE 8080"));
  // Every folder the CMake build reads sources from is copied into the build stage.
  const std::string cmake = read_all(root / "CMakeLists.txt");
  for (const char* folder :
       {"engine", "codec", "storage", "robot_adapters", "server", "api_spec", "bench"})
    CHECK(cmake.find(std::string(folder) + "/") != std::string::npos);
  for (const char* folder :
       {"engine", "codec", "storage", "robot_adapters", "server", "api_spec", "bench"}) {
    INFO(folder);
    CHECK(has_line(std::string("COPY ") + folder + " " + folder));
  }
  CHECK(has_line("COPY tests/support tests/support"));
  const std::string ignore = read_all(root / ".dockerignore");
  for (const char* entry : {".git\n", "build\n", "**/node_modules\n"}) {
    INFO(entry);
    CHECK(ignore.find(entry) != std::string::npos);
  }
}
