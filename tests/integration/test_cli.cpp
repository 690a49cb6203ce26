// The command line: help on every subcommand, and `seed`, the import decision of `make run`.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>

#include "tests/support/command.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

const std::string kBin = ASR_SERVER_BIN;
const std::string kManifest = std::string(ASR_SOURCE_DIR) + "/data/demo-data.txt";

// The subcommands the top-level usage lists (under "Commands:", "  NAME  summary").
std::set<std::string> listed_commands() {
  const auto [code, out] = run_command(kBin + " --help");
  REQUIRE(code == 0);
  std::set<std::string> names;
  const std::regex line(R"(^  ([a-z][a-z-]*)  +\S)");
  std::istringstream in(out.substr(out.find("Commands:")));
  for (std::string l; std::getline(in, l);) {
    if (l.empty() && !names.empty()) break;  // the end of the list
    std::smatch m;
    if (std::regex_search(l, m, line)) names.insert(m[1]);
  }
  return names;
}

std::size_t category_count(const std::string& db) {
  TestServer s({"--db", db});
  return s.get("/v1/scene-categories").json()["scene_categories"].size();
}

// Files in `dir` whose name contains `part`.
int files_containing(const std::string& dir, const std::string& part) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    n += e.path().filename().string().find(part) != std::string::npos;
  return n;
}

}  // namespace

TEST_CASE("every subcommand answers --help with its usage and exit 0", "[cli]") {
  const auto commands = listed_commands();
  CHECK(commands.count("serve") == 1);
  CHECK(commands.count("import") == 1);
  CHECK(commands.count("seed") == 1);
  CHECK(commands.count("sim-robot") == 1);
  for (const auto& c : commands) {
    for (const char* flag : {"--help", "-h"}) {
      INFO(c << " " << flag);
      const auto [code, out] = run_command(kBin + " " + c + " " + flag + " 2>&1");
      CHECK(code == 0);
      CHECK(out.find("asr-server " + c) != std::string::npos);
    }
    // A wrong option is still a usage error (2), not help.
    CHECK(run_command(kBin + " " + c + " --no-such-option 2>&1").first == 2);
  }
  CHECK(run_command(kBin + " 2>&1").first == 2);
  CHECK(run_command(kBin + " --help").first == 0);
  CHECK(run_command(kBin + " frobnicate 2>&1").first == 2);
}

TEST_CASE("a mistyped command or option is a short error that says what was meant", "[cli]") {
  const auto lines = [](const std::string& text) {
    return std::count(text.begin(), text.end(), '\n');
  };
  {
    const auto [code, out] = run_command(kBin + " serv 2>&1");
    CHECK(code == 2);
    CHECK(out.find("unknown command 'serv' (did you mean serve?)") != std::string::npos);
    CHECK(lines(out) <= 2);  // the error stays on screen: no help text after it
  }
  {
    const auto [code, out] = run_command(kBin + " serve --max-event-stream 5 2>&1");
    CHECK(code == 2);
    CHECK(out.find("(did you mean --max-event-streams?)") != std::string::npos);
    CHECK(out.find("asr-server serve --help") != std::string::npos);
    CHECK(lines(out) <= 2);
  }
  {
    const auto [code, out] = run_command(kBin + " import --environmnet x f.xml 2>&1");
    CHECK(code == 2);
    CHECK(out.find("did you mean --environment?") != std::string::npos);
  }
  {  // nothing close: no guess
    const auto [code, out] = run_command(kBin + " serve --frobnicate 2>&1");
    CHECK(code == 2);
    CHECK(out.find("unknown option '--frobnicate'") != std::string::npos);
    CHECK(out.find("did you mean") == std::string::npos);
  }
}

TEST_CASE("numbers on the command line are decimal, finite and in range", "[cli]") {
  for (const char* bad :
       {"--port 0x10", "--port 70000", "--port 08x", "--workers -1", "--compute-deadline nan",
        "--compute-deadline inf", "--compute-deadline 0", "--session-retention-days 1e9"}) {
    INFO(bad);
    const auto [code, out] = run_command(kBin + " serve " + bad + " 2>&1");
    CHECK(code == 2);
    const std::string flag = std::string(bad).substr(0, std::string(bad).find(' '));
    CHECK(out.find(flag + ":") != std::string::npos);  // the message names the flag
  }
}

TEST_CASE("sim-robot's sensing flags: a preset and values in range, each named when bad", "[cli]") {
  const auto [help_code, help] = run_command(kBin + " sim-robot --help 2>&1");
  CHECK(help_code == 0);
  for (const char* flag : {"--detector", "--position-noise", "--false-positive-rate",
                           "--edge-miss-probability", "--base-position-noise", "--ptu-noise"})
    CHECK(help.find(flag) != std::string::npos);
  for (const char* bad : {"--detector blurry", "--false-positive-rate 2", "--position-noise -1",
                          "--ptu-noise nan", "--base-position-noise 5"}) {
    INFO(bad);
    const auto [code, out] = run_command(kBin + " sim-robot --environment e " + bad + " 2>&1");
    CHECK(code == 2);
    const std::string flag = std::string(bad).substr(0, std::string(bad).find(' '));
    CHECK(out.find(flag) != std::string::npos);
  }
}

TEST_CASE("a bad ASR_* variable is named in the error", "[cli]") {
  const auto [code, out] = run_command("ASR_MAX_EVENT_STREAMS=0 " + kBin + " serve 2>&1");
  CHECK(code == 2);
  CHECK(out.find("--max-event-streams") != std::string::npos);
  CHECK(out.find("(from ASR_MAX_EVENT_STREAMS)") != std::string::npos);
  // The flag wins over the variable, and then the variable is not blamed.
  const auto [code2, out2] = run_command("ASR_PORT=1 " + kBin + " serve --port 99999 2>&1");
  CHECK(code2 == 2);
  CHECK(out2.find("(from ASR_PORT)") == std::string::npos);
}

TEST_CASE("every serve flag has an ASR_* variable, a default and a line of help", "[cli]") {
  const auto [code, out] = run_command(kBin + " serve --help");
  REQUIRE(code == 0);
  const std::regex option_line(R"(^ +(--[a-z-]+)(.*)$)");
  std::istringstream in(out);
  std::set<std::string> variables;
  int options = 0;
  for (std::string l; std::getline(in, l);) {
    std::smatch m;
    if (!std::regex_search(l, m, option_line)) continue;
    ++options;
    INFO(l);
    const std::string rest = m[2];
    const auto env = rest.find("(Env:ASR_");
    CHECK(env != std::string::npos);
    if (env != std::string::npos)
      variables.insert(rest.substr(env + 5, rest.find(')', env) - env - 5));
  }
  CHECK(options >= 25);
  CHECK(variables.size() == static_cast<std::size_t>(options));  // one variable per flag
  for (const char* v :
       {"ASR_DB", "ASR_PORT", "ASR_MAX_EVENT_STREAMS", "ASR_TOKENS_FILE", "ASR_NO_RESUME"})
    CHECK(variables.count(v) == 1);
}

TEST_CASE("seed imports the demo data into a new database, with the object metadata",
          "[cli][seed]") {
  TempDir dir;
  const std::string db = dir.file("demo.sqlite");
  const auto [code, out] = run_command(kBin + " seed --db " + db + " " + kManifest + " 2>&1");
  INFO(out);
  REQUIRE(code == 0);
  CHECK(out.find("seeded") != std::string::npos);
  TestServer s({"--db", db});
  const auto cats = s.get("/v1/scene-categories").json()["scene_categories"];
  CHECK(cats.size() == 6);
  for (const char* env : {"story_1", "story_1_all_in_schrank", "scene_a", "scene_b"}) {
    INFO(env);
    CHECK(s.get(std::string("/v1/environments/") + env + "?cells=false").status == 200);
  }
  // The asr-ros object metadata: real lines of sight and rotation invariance.
  const auto cup = s.get("/v1/object-types/Cup").json();
  CHECK(cup["rotation_invariant"] == true);
  CHECK(cup["bounding_box_default"] == false);
  const auto marker = s.get("/v1/object-types/marker_1").json();
  CHECK(marker["lines_of_sight_default"] == false);
  CHECK(files_containing(dir.path(), ".seeding") == 0);
}

TEST_CASE("seed decides by what the database holds, not by whether its file exists",
          "[cli][seed]") {
  TempDir dir;
  const std::string db = dir.file("asr.sqlite");
  // A database file without categories (here: a serve that could not bind left it behind,
  // plus one object type of the user's).
  {
    TestServer busy;
    const auto [code, out] = run_command(kBin + " serve --db " + db + " --port " +
                                         std::to_string(busy.port()) + " 2>&1");
    CHECK(code != 0);
  }
  REQUIRE(run_command(kBin + " import --db " + db + " " + ASR_SOURCE_DIR +
                      "/data/asr-ros-objects/textured_objects/Smacks/normals.nv.txt")
              .first == 0);
  REQUIRE(category_count(db) == 0);
  const auto [code, out] = run_command(kBin + " seed --db " + db + " " + kManifest + " 2>&1");
  INFO(out);
  CHECK(code == 0);
  CHECK(category_count(db) == 6);
  // Seeded again: nothing happens, and it says so.
  const auto before = fs::file_size(db);
  const auto [code2, out2] = run_command(kBin + " seed --db " + db + " " + kManifest + " 2>&1");
  CHECK(code2 == 0);
  CHECK(out2.find("already holds 6 scene categories; nothing imported") != std::string::npos);
  CHECK(fs::file_size(db) == before);
  CHECK(category_count(db) == 6);
}

TEST_CASE("a failed seed leaves no half-made database behind", "[cli][seed]") {
  TempDir dir;
  // A manifest whose second import fails (a truncated SQLite file).
  const std::string good =
      std::string(ASR_SOURCE_DIR) + "/data/asr-ros/recordings/breakfast_merge.sqlite";
  {
    std::ifstream in(std::string(ASR_SOURCE_DIR) + "/data/asr-ros/recordings/story_1.sqlite",
                     std::ios::binary);
    std::string head(60000, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    std::ofstream(dir.file("broken.sqlite"), std::ios::binary) << head;
  }
  fs::copy_file(good, dir.file("breakfast.sqlite"));
  std::ofstream(dir.file("manifest.txt")) << "# test\nbreakfast.sqlite\nbroken.sqlite\n";

  SECTION("no database yet: none is created") {
    const std::string db = dir.file("new.sqlite");
    const auto [code, out] =
        run_command(kBin + " seed --db " + db + " " + dir.file("manifest.txt") + " 2>&1");
    INFO(out);
    CHECK(code == 1);
    CHECK(out.find("broken.sqlite") != std::string::npos);
    CHECK(out.find("unchanged") != std::string::npos);
    CHECK_FALSE(fs::exists(db));
  }
  SECTION("an existing database without categories: left as it was") {
    const std::string db = dir.file("old.sqlite");
    REQUIRE(run_command(kBin + " import --db " + db + " " + ASR_SOURCE_DIR +
                        "/data/asr-ros/worlds/bounding_box_corners.xml")
                .first == 0);
    const auto [code, out] =
        run_command(kBin + " seed --db " + db + " " + dir.file("manifest.txt") + " 2>&1");
    CHECK(code == 1);
    TestServer s({"--db", db});
    CHECK(s.get("/v1/scene-categories").json()["scene_categories"].empty());
    CHECK(s.get("/v1/object-types").json()["object_types"].size() == 3);
  }
  CHECK(files_containing(dir.path(), ".seeding") == 0);
  // A manifest naming a file that does not exist names its line.
  std::ofstream(dir.file("missing.txt")) << "\n\nnot-there.sqlite\n";
  const auto [code, out] = run_command(kBin + " seed --db " + dir.file("x.sqlite") + " " +
                                       dir.file("missing.txt") + " 2>&1");
  CHECK(code == 1);
  CHECK(out.find("missing.txt:3") != std::string::npos);
  CHECK_FALSE(fs::exists(dir.file("x.sqlite")));
}

TEST_CASE("make run's script seeds once, then serves", "[cli][seed]") {
  TempDir dir;
  const std::string db = dir.file("run.sqlite");
  // The script ends in `exec serve`: run it on a port that is taken so that it returns.
  TestServer busy;
  const std::string script = std::string("cd ") + ASR_SOURCE_DIR + " && bash scripts/run-demo.sh " +
                             kBin + " " + db + " 127.0.0.1 " + std::to_string(busy.port()) +
                             " 2>&1";
  const auto [code, out] = run_command(script);
  INFO(out);
  CHECK(code != 0);  // the port was taken
  CHECK(out.find("seeded") != std::string::npos);
  CHECK(category_count(db) == 6);
  const auto [code2, out2] = run_command(script);
  CHECK(out2.find("already holds 6 scene categories") != std::string::npos);
}

TEST_CASE("make demo: succeeds on the demo data, and a failing session exits non-zero",
          "[cli][demo]") {
  TempDir dir;
  const std::string db = dir.file("demo.sqlite");
  REQUIRE(run_command(kBin + " seed --db " + db + " " + kManifest).first == 0);
  TestServer s({"--db", db});
  const std::string demo = std::string("python3 ") + ASR_SOURCE_DIR +
                           "/scripts/demo.py --server http://127.0.0.1:" + std::to_string(s.port());
  {
    const auto [code, out] = run_command(demo + " 2>&1");
    INFO(out);
    CHECK(code == 0);
    CHECK(out.find("SUCCESS: found_all_required_scenes") != std::string::npos);
    CHECK(out.find("required Gedeck_Schrank_2 >= 0.85: met") != std::string::npos);
    // Every found object is listed with its distance to the world's placement, all within 5 cm.
    const std::regex row(R"(\n    (\S+) +(\S+) +([0-9.]+) m)");
    int rows = 0;
    for (auto it = std::sregex_iterator(out.begin(), out.end(), row); it != std::sregex_iterator();
         ++it) {
      CHECK(std::stod((*it)[3]) < 0.05);
      ++rows;
    }
    CHECK(rows == 9);
  }
  for (const char* world : {"scene_a", "scene_b"}) {
    const auto [code, out] = run_command(demo + " --world " + world + " 2>&1");
    INFO(out);
    CHECK(code == 0);
  }
  {
    const auto [code, out] = run_command(demo + " --max-views 2 2>&1");
    INFO(out);
    CHECK(code == 1);
    CHECK(out.find("FAILED: limit_reached (max_views)") != std::string::npos);
    CHECK(out.find("NOT met") != std::string::npos);
    CHECK(out.find("Traceback") == std::string::npos);
  }
  {
    // The server's problem detail, not a traceback.
    const auto [code, out] = run_command(demo + " --world story_1 2>&1 --seed -5");
    INFO(out);
    CHECK(code == 1);
    CHECK(out.find("the server said no") != std::string::npos);
    CHECK(out.find("/seed") != std::string::npos);
    CHECK(out.find("Traceback") == std::string::npos);
  }
}

TEST_CASE(
    "the README's curl walkthrough runs as pasted on the demo data (clients/curl/walkthrough.sh)",
    "[cli][readme]") {
  TempDir dir;
  const std::string db = dir.file("readme.sqlite");
  REQUIRE(run_command(kBin + " seed --db " + db + " " + kManifest).first == 0);
  TestServer s({"--db", db});
  // clients/curl/walkthrough.sh runs the first sh block after the walkthrough's heading.
  const auto [code, out] =
      run_command(std::string(ASR_SOURCE_DIR) + "/clients/curl/walkthrough.sh http://127.0.0.1:" +
                  std::to_string(s.port()) + " 2>&1");
  REQUIRE(out.find("walkthrough.sh: no walkthrough block") == std::string::npos);
  INFO(out);
  CHECK(code == 0);
  // Only the deliberately bad request is refused, naming its field.
  std::size_t refusals = 0;
  for (auto p = out.find("\"status\":4"); p != std::string::npos;
       p = out.find("\"status\":4", p + 1))
    ++refusals;
  CHECK(refusals == 1);
  CHECK(out.find(R"("pointer":"/snapshots/0/objects/0/pose/orientation")") != std::string::npos);
  CHECK(out.find(R"("skipped":["scene_a","scene_b"])") != std::string::npos);
  CHECK(out.find(R"("outcome":"found_all_required_scenes")") != std::string::npos);
  CHECK(out.find(R"({"detection_seconds":2.5,"bounding_box_default":false})") != std::string::npos);
}

TEST_CASE("healthcheck: 0 for a ready server, 1 for none, serve --seed seeds an empty database",
          "[cli][docker]") {
  TempDir dir;
  const std::string db = dir.file("image.sqlite");
  TestServer s({"--db", db, "--seed", kManifest});
  const auto seeded = s.get("/v1/scene-categories").json()["scene_categories"].size();
  CHECK(seeded >= 4);
  CHECK(run_command(kBin + " healthcheck --url http://127.0.0.1:" + std::to_string(s.port()) +
                    "/readyz")
            .first == 0);
  CHECK(run_command(kBin + " healthcheck --url http://127.0.0.1:9/readyz 2>&1").first == 1);
  CHECK(run_command(kBin + " healthcheck --url http://127.0.0.1:" + std::to_string(s.port()) +
                    "/nowhere 2>&1")
            .first == 1);
  s.stop();
  // A second start keeps what is there: nothing is imported twice.
  TestServer again({"--db", db, "--seed", kManifest});
  CHECK(again.get("/v1/scene-categories").json()["scene_categories"].size() == seeded);
}
