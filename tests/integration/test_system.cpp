#include <catch2/catch.hpp>
#include <fstream>
#include <sstream>
#include <thread>

#include "tests/support/temp_dir.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;

TEST_CASE("health, readiness and the served spec", "[http][system]") {
  TestServer s;
  auto live = s.get("/livez");
  CHECK(live.status == 200);
  CHECK(live.json()["status"] == "ok");
  auto ready = s.get("/readyz");
  CHECK(ready.status == 200);
  auto spec = s.get("/v1/openapi.yaml");
  CHECK(spec.status == 200);
  CHECK(spec.body == slurp(std::string(ASR_SOURCE_DIR) + "/api_spec/openapi.yaml"));
  CHECK(s.stop() == 0);
}

TEST_CASE("metrics count requests per route template and status", "[http][system]") {
  TestServer s;
  for (int i = 0; i < 3; ++i) s.get("/v1/scene-categories/nope");
  s.get("/v1/scene-categories");
  auto m = s.get("/metrics");
  REQUIRE(m.status == 200);
  CHECK(m.content_type.rfind("text/plain", 0) == 0);
  CHECK(m.body.find("asr_http_requests_total{route=\"/v1/scene-categories/{name}\",method=\"GET\","
                    "status=\"404\"} 3") != std::string::npos);
  CHECK(m.body.find("asr_http_requests_total{route=\"/v1/scene-categories\",method=\"GET\","
                    "status=\"200\"} 1") != std::string::npos);
  CHECK(m.body.find("asr_http_request_duration_seconds_count{route=\"/v1/scene-categories/{name}\","
                    "method=\"GET\"} 3") != std::string::npos);
  CHECK(m.body.find("le=\"+Inf\"") != std::string::npos);
  // The service: sessions, the database, the build, the process.
  CHECK(m.body.find("asr_sessions_running 0\n") != std::string::npos);
  CHECK(m.body.find("asr_sessions{outcome=\"open\"} 0\n") != std::string::npos);
  CHECK(m.body.find("asr_build_info{version=\"0.1.0\"} 1") != std::string::npos);
  auto value = [&](const std::string& name) {  // the sample line, not its HELP line
    const auto at = m.body.find("\n" + name + " ");
    REQUIRE(at != std::string::npos);
    return std::stod(m.body.substr(at + name.size() + 2));
  };
  CHECK(value("asr_database_bytes") > 0);
  CHECK(value("process_resident_memory_bytes") > 1e6);
  CHECK(m.body.find("process_open_fds ") != std::string::npos);
  CHECK(m.body.find("process_cpu_seconds_total ") != std::string::npos);
}

TEST_CASE("unknown paths are 404 and wrong methods 405 with Allow", "[http][system]") {
  TestServer s;
  auto r = http_request(s.port(), "GET", "/v1/nothing-here");
  CHECK(r.status == 404);
  CHECK(r.content_type == "application/problem+json");
  auto m = s.request("PATCH", "/v1/scene-categories");
  CHECK(m.status == 405);
  CHECK(m.header("allow").find("POST") != std::string::npos);
}

TEST_CASE("SIGTERM drains an in-flight request, then exits 0 and keeps the data",
          "[http][system]") {
  TempDir dir;
  const std::string file = dir.file("drain.sqlite");
  const std::string db = slurp(asr_ros_data("recordings/legacy/levels.sqlite"));
  HttpResult result;
  {
    TestServer s({"--db", file});
    std::string client_error;
    std::thread client([&] {
      try {
        result = http_request(s.port(), "POST", "/v1/imports", db, "application/vnd.sqlite3");
      } catch (const std::exception& e) {
        client_error = e.what();
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const int code = s.stop();
    client.join();
    INFO("client error: " << client_error);
    CHECK(client_error.empty());
    CHECK(code == 0);
    CHECK(result.status == 201);
  }
  TestServer s({"--db", file});
  auto r = s.get("/v1/scene-categories/pattern0");
  REQUIRE(r.status == 200);
  CHECK(r.json()["snapshot_count"] == 400);
  CHECK(r.json()["has_model"] == true);
}

TEST_CASE("a restarted server on the same database serves what was stored", "[http][system]") {
  TempDir dir;
  const std::string db = dir.file("keep.sqlite");
  {
    TestServer s({"--db", db});
    REQUIRE(s.post_json("/v1/scene-categories", R"({"name":"kept"})").status == 201);
    CHECK(s.stop() == 0);
  }
  TestServer s({"--db", db});
  auto r = s.get("/v1/scene-categories/kept");
  CHECK(r.status == 200);
}
