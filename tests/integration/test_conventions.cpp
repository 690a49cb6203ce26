// The HTTP conventions of every route: Date and request ids, the access log, 204 without body
// headers, 406, 400 for unknown query parameters, ETags with If-None-Match and If-Match,
// pagination, Idempotency-Key, Location on every 201, HEAD, CORS, 431 for headers over 8 KB.
#include <catch2/catch.hpp>
#include <fstream>
#include <set>
#include <thread>

#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST_CASE("conventions: Date, request ids and the access log, 204 has no body headers",
          "[http][conventions]") {
  TestServer s;
  const auto r = s.request("GET", "/livez", "", "", {{"X-Request-Id", "trace-42"}});
  CHECK(!r.header("date").empty());
  CHECK(r.header("date").ends_with(" GMT"));
  CHECK(r.header("x-request-id") == "trace-42");
  const auto made = s.get("/livez");
  CHECK(made.header("x-request-id").size() == 16);
  CHECK(s.request("GET", "/livez", "", "", {{"X-Request-Id", "no spaces allowed"}})
            .header("x-request-id") != "no spaces allowed");
  s.put_json("/v1/object-types/Cup", "{}");
  const auto del = s.del("/v1/object-types/Cup");
  CHECK(del.status == 204);
  CHECK(del.header("content-type").empty());
  CHECK(del.body.empty());
  // One JSON line per request, with its id.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const std::string log = read_file(s.access_log_path());
  std::size_t lines = 0;
  bool traced = false;
  std::size_t start = 0;
  while (start < log.size()) {
    const auto end = log.find('\n', start);
    const json line = json::parse(log.substr(start, end - start));
    CHECK(line.contains("ms"));
    traced = traced || (line["request_id"] == "trace-42" && line["status"] == 200 &&
                        line["target"] == "/livez");
    ++lines;
    start = end + 1;
  }
  CHECK(lines == 5);  // the five requests above
  CHECK(traced);
}

TEST_CASE("conventions: 406 for an Accept we cannot serve, 400 for an unknown query parameter",
          "[http][conventions]") {
  TestServer s;
  const auto xml = s.request("GET", "/v1/object-types", "", "", {{"Accept", "application/xml"}});
  CHECK(xml.status == 406);
  CHECK(xml.json()["pointer"] == "Accept");
  CHECK(s.request("GET", "/v1/object-types", "", "", {{"Accept", "application/json;q=0, */*;q=0"}})
            .status == 406);
  for (const char* ok :
       {"application/json", "application/*", "*/*", "text/html, application/json;q=0.5"})
    CHECK(s.request("GET", "/v1/object-types", "", "", {{"Accept", ok}}).status == 200);
  CHECK(s.request("GET", "/v1/openapi.yaml", "", "", {{"Accept", "application/yaml"}}).status ==
        200);
  CHECK(s.request("GET", "/v1/openapi.yaml", "", "", {{"Accept", "application/json"}}).status ==
        406);
  const auto q = s.get("/v1/object-types?limt=5");
  CHECK(q.status == 400);
  CHECK(q.json()["pointer"] == "limt");
  CHECK(q.json()["detail"].get<std::string>().find("limit, after") != std::string::npos);
  CHECK(s.get("/livez?verbose=1").status == 400);
  CHECK(s.get("/v1/object-types?limit=0").status == 400);
}

TEST_CASE("conventions: headers over 8 KB get a 431 problem on every route, as the spec says",
          "[http][conventions]") {
  TestServer s;
  const std::string long_value(10'000, 'a');
  // A long query string and a long header, on routes of each kind (the contract check of every
  // answer fails on a status the spec does not list for the operation).
  const std::pair<const char*, const char*> routes[] = {{"GET", "/v1/sessions"},
                                                        {"GET", "/v1/scene-categories"},
                                                        {"POST", "/v1/recognize"},
                                                        {"POST", "/v1/next-best-view"},
                                                        {"GET", "/v1/sessions/s-1/events"},
                                                        {"DELETE", "/v1/object-types/Cup"},
                                                        {"GET", "/livez"}};
  for (const auto& [method, path] : routes) {
    const auto query =
        s.request(method, std::string(path) + "?after=" + long_value, "{}", "application/json");
    CHECK(query.status == 431);
    CHECK(query.content_type == "application/problem+json");
    CHECK(query.json()["status"] == 431);
    const auto header =
        s.request(method, path, "{}", "application/json", {{"X-Padding", long_value}});
    CHECK(header.status == 431);
  }
  CHECK(s.get("/livez").status == 200);  // and the server goes on
}

TEST_CASE("conventions: strong ETags, If-None-Match -> 304, If-Match -> 412 on a stale write",
          "[http][conventions]") {
  TestServer s;
  s.put_json("/v1/object-types/Cup", R"({"detection_seconds": 2.5})");
  const auto first = s.get("/v1/object-types/Cup");
  const std::string etag = first.header("etag");
  REQUIRE(etag.size() == 18);                                   // "<16 hex>"
  CHECK(s.get("/v1/object-types/Cup").header("etag") == etag);  // the same bytes, the same tag
  const auto cached = s.request("GET", "/v1/object-types/Cup", "", "", {{"If-None-Match", etag}});
  CHECK(cached.status == 304);
  CHECK(cached.body.empty());
  CHECK(s.request("GET", "/v1/object-types/Cup", "", "", {{"If-None-Match", "\"other\""}}).status ==
        200);
  // A write based on an old representation is refused and changes nothing.
  const auto stale = s.request("PUT", "/v1/object-types/Cup", R"({"detection_seconds": 9})",
                               "application/json", {{"If-Match", "\"0000000000000000\""}});
  CHECK(stale.status == 412);
  CHECK(stale.json()["pointer"] == "If-Match");
  CHECK(s.get("/v1/object-types/Cup").json()["detection_seconds"] == 2.5);
  const auto fresh = s.request("PUT", "/v1/object-types/Cup", R"({"detection_seconds": 9})",
                               "application/json", {{"If-Match", etag}});
  CHECK(fresh.status == 200);
  CHECK(s.get("/v1/object-types/Cup").header("etag") != etag);
  CHECK(s.request("DELETE", "/v1/object-types/Cup", "", "", {{"If-Match", etag}}).status == 412);
  CHECK(s.request("DELETE", "/v1/object-types/Cup", "", "", {{"If-Match", "*"}}).status == 204);
  CHECK(s.request("DELETE", "/v1/object-types/Cup", "", "", {{"If-Match", "*"}}).status == 412);
  // HEAD answers like GET, without the body.
  s.put_json("/v1/object-types/Plate", "{}");
  const auto head = http_request(s.port(), "HEAD", "/v1/object-types/Plate");
  CHECK(head.status == 200);
  CHECK(head.body.empty());
  CHECK(head.header("etag") == s.get("/v1/object-types/Plate").header("etag"));
}

TEST_CASE("conventions: every list pages with limit and an after cursor", "[http][conventions]") {
  TestServer s;
  std::set<std::string> made;
  for (int i = 0; i < 7; ++i) {
    const std::string t = "Type" + std::to_string(i);
    REQUIRE(s.put_json("/v1/object-types/" + t, "{}").status == 201);
    made.insert(t);
  }
  std::set<std::string> seen;
  std::string next = "/v1/object-types?limit=3";
  int pages = 0;
  while (!next.empty()) {
    const auto page = s.get(next).json();
    CHECK(page["object_types"].size() <= 3);
    for (const auto& t : page["object_types"]) CHECK(seen.insert(t["type"]).second);  // no repeats
    next = page["next"].is_null() ? "" : page["next"].get<std::string>();
    ++pages;
  }
  CHECK(pages == 3);
  CHECK(seen == made);
  const auto all = s.get("/v1/object-types").json();
  CHECK(all["object_types"].size() == 7);
  CHECK(all["next"].is_null());
  for (const char* list : {"/v1/scene-categories", "/v1/environments", "/v1/sessions"}) {
    const auto page = s.get(std::string(list) + "?limit=1").json();
    CHECK(page["next"].is_null());  // empty lists
  }
}

TEST_CASE("conventions: sessions list newest first, or oldest first, across pages",
          "[http][conventions]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  std::vector<std::string> created;  // in creation order
  for (int i = 0; i < 7; ++i) {
    const auto a =
        s.post_json("/v1/sessions",
                    R"({"environment":"story_1","seed":)" + std::to_string(i) +
                        R"(,"robot":{"adapter":"sim","start":{"x":-1.1,"y":-0.34,"theta":1.92}}})");
    INFO(a.body);
    REQUIRE(a.status == 201);
    created.push_back(a.json()["id"]);
  }
  const auto walk = [&](std::string next) {
    std::vector<std::string> ids;
    while (!next.empty()) {
      const auto page = s.get(next).json();
      CHECK(page["sessions"].size() <= 3);
      for (const auto& item : page["sessions"]) ids.push_back(item["id"]);
      next = page["next"].is_null() ? "" : page["next"].get<std::string>();
    }
    return ids;
  };
  const std::vector<std::string> newest(created.rbegin(), created.rend());
  CHECK(walk("/v1/sessions?limit=3") == newest);
  CHECK(walk("/v1/sessions?limit=3&order=newest") == newest);
  CHECK(walk("/v1/sessions?limit=3&order=oldest") == created);
  const auto bad = s.get("/v1/sessions?order=recent");
  CHECK(bad.status == 400);
  CHECK(bad.json()["pointer"] == "order");
}

TEST_CASE("conventions: Idempotency-Key replays the first answer, once", "[http][conventions]") {
  TempDir dir;
  TestServer s({"--db", import_story_db(dir)});
  const std::string body = R"({"environment":"story_1","seed":3,"limits":{"max_views":2},
    "robot":{"adapter":"sim","start":{"x":-1.1,"y":-0.34,"theta":1.92}}})";
  const std::vector<std::pair<std::string, std::string>> key = {{"Idempotency-Key", "create-1"}};
  const auto a = s.request("POST", "/v1/sessions", body, "application/json", key);
  const auto b = s.request("POST", "/v1/sessions", body, "application/json", key);
  REQUIRE(a.status == 201);
  CHECK(b.status == 201);
  CHECK(b.json()["id"] == a.json()["id"]);
  CHECK(b.header("location") == a.header("location"));
  CHECK(b.header("idempotent-replayed") == "true");
  CHECK(s.get("/v1/sessions").json()["sessions"].size() == 1);
  const auto other = s.request(
      "POST", "/v1/sessions",
      R"({"environment":"story_1","robot":{"adapter":"sim","start":{"x":0,"y":0,"theta":0}}})",
      "application/json", key);
  CHECK(other.status == 422);
  CHECK(other.json()["pointer"] == "Idempotency-Key");
  CHECK(s.request("POST", "/v1/sessions", body, "application/json").json()["id"] != a.json()["id"]);
  // Imports: a 201 says where, and the same key does not import twice.
  const std::string world = read_file(asr_ros_data("worlds/story_1_all_in_schrank.xml"));
  const auto i1 = s.request("POST", "/v1/imports?environment=cupboard", world, "application/xml",
                            {{"Idempotency-Key", "w-1"}});
  CHECK(i1.status == 201);
  CHECK(i1.header("location") == "/v1/environments/cupboard");
  const auto i2 = s.request("POST", "/v1/imports?environment=cupboard", world, "application/xml",
                            {{"Idempotency-Key", "w-1"}});
  CHECK(i2.body == i1.body);
  CHECK(i2.header("idempotent-replayed") == "true");
  // A category and a demonstration (the README's block pasted twice): the same answers, once.
  const std::string category = R"({"name":"my_table","description":"cup beside a plate"})";
  const auto c1 = s.request("POST", "/v1/scene-categories", category, "application/json",
                            {{"Idempotency-Key", "readme-my_table"}});
  const auto c2 = s.request("POST", "/v1/scene-categories", category, "application/json",
                            {{"Idempotency-Key", "readme-my_table"}});
  CHECK(c1.status == 201);
  CHECK(c2.status == 201);
  CHECK(c2.json()["name"] == "my_table");
  CHECK(s.post_json("/v1/scene-categories", category).status == 409);  // without a key
  const std::string demo =
      R"({"snapshots":[{"objects":[{"type":"Cup","id":"1","pose":{"position":[0.5,0.1,0.75],)"
      R"("orientation":[1,0,0,0]}}]}]})";
  const auto d1 = s.request("POST", "/v1/scene-categories/my_table/demonstrations", demo,
                            "application/json", {{"Idempotency-Key", "readme-demo"}});
  const auto d2 = s.request("POST", "/v1/scene-categories/my_table/demonstrations", demo,
                            "application/json", {{"Idempotency-Key", "readme-demo"}});
  CHECK(d1.status == 201);
  CHECK(d2.json()["id"] == d1.json()["id"]);
  CHECK(d2.header("idempotent-replayed") == "true");
  CHECK(s.get("/v1/scene-categories/my_table/demonstrations").json()["demonstrations"].size() == 1);
  // Other POSTs ignore the header: a recognition is no creation.
  CHECK(s.request("POST", "/v1/recognize", R"({"objects":[]})", "application/json",
                  {{"Idempotency-Key", "readme-demo"}})
            .header("idempotent-replayed")
            .empty());
}

TEST_CASE("conventions: CORS only when asked for, with preflights", "[http][conventions]") {
  {
    TestServer s;
    CHECK(s.get("/livez").header("access-control-allow-origin").empty());
    CHECK(http_request(s.port(), "OPTIONS", "/v1/object-types").status == 405);
  }
  TestServer s({"--cors-origin", "http://viewer.example"});
  const auto r =
      s.request("GET", "/v1/object-types", "", "", {{"Origin", "http://viewer.example"}});
  CHECK(r.header("access-control-allow-origin") == "http://viewer.example");
  CHECK(r.header("access-control-expose-headers").find("ETag") != std::string::npos);
  CHECK(s.request("GET", "/v1/object-types", "", "", {{"Origin", "http://evil.example"}})
            .header("access-control-allow-origin")
            .empty());
  const auto pre =
      http_request(s.port(), "OPTIONS", "/v1/object-types/Cup", "", "",
                   {{"Origin", "http://viewer.example"}, {"Access-Control-Request-Method", "PUT"}});
  CHECK(pre.status == 204);
  CHECK(pre.header("access-control-allow-methods").find("PUT") != std::string::npos);
  CHECK(pre.header("access-control-allow-headers").find("If-Match") != std::string::npos);
}
