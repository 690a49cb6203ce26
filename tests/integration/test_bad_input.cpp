#include <catch2/catch.hpp>

#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {
const char* kGoodObject =
    R"({"type":"Cup","id":"1","pose":{"position":[0,0,0],"orientation":[1,0,0,0]}})";

std::string demo_with(const std::string& last_object) {
  return std::string(R"({"snapshots":[{"objects":[)") + kGoodObject + "]},{\"objects\":[" +
         kGoodObject + "," + last_object + "]}]}";
}

void expect_problem(const HttpResult& r, int status, const std::string& pointer = "") {
  CHECK(r.status == status);
  CHECK(r.content_type == "application/problem+json");
  const auto j = r.json();
  CHECK(j["status"] == status);
  CHECK(j["detail"].is_string());
  if (!pointer.empty()) CHECK(j.value("pointer", "") == pointer);
}
}  // namespace

TEST_CASE("malformed JSON, NaN and Infinity literals are 400", "[http][bad-input]") {
  TestServer s;
  expect_problem(s.post_json("/v1/scene-categories", R"({"name": )"), 400);
  expect_problem(s.post_json("/v1/scene-categories", R"({"name": "x",})"), 400);
  expect_problem(s.post_json("/v1/scene-categories", ""), 400);
  s.post_json("/v1/scene-categories", R"({"name":"c"})");
  expect_problem(
      s.post_json(
          "/v1/scene-categories/c/demonstrations",
          demo_with(R"({"type":"P","pose":{"position":[NaN,0,0],"orientation":[1,0,0,0]}})")),
      400);
  expect_problem(
      s.post_json(
          "/v1/scene-categories/c/demonstrations",
          demo_with(R"({"type":"P","pose":{"position":[Infinity,0,0],"orientation":[1,0,0,0]}})")),
      400);
}

TEST_CASE("an unknown field that is a near miss says which field was meant", "[http][bad-input]") {
  TestServer s;
  const auto r = s.post_json("/v1/scene-categories", R"({"name":"x","descripton":"a"})");
  expect_problem(r, 422, "/descripton");
  CHECK(r.json()["detail"].get<std::string>().find("did you mean 'description'?") !=
        std::string::npos);
  const auto far = s.post_json("/v1/scene-categories", R"({"name":"x","colour":"red"})");
  expect_problem(far, 422, "/colour");
  CHECK(far.json()["detail"].get<std::string>().find("did you mean") == std::string::npos);
  // The next-best-view parameters are read from one table: a typo there is caught the same way.
  const auto nbv = s.post_json("/v1/next-best-view",
                               R"({"predictions":[{"type":"Cup","pose":{"position":[1,0,0.8],)"
                               R"("orientation":[1,0,0,0]}}],"robot":{"x":0,"y":0,"theta":0,)"
                               R"("pan":0,"tilt":0},"parameters":{"fcp":3}})");
  expect_problem(nbv, 422, "/parameters/fcp");
  CHECK(nbv.json()["detail"].get<std::string>().find("did you mean 'fcp_m'?") != std::string::npos);
}

TEST_CASE("number literals beyond the double range are 400, out-of-range values 422",
          "[http][bad-input]") {
  TestServer s;
  s.post_json("/v1/scene-categories", R"({"name":"c"})");
  auto r = s.post_json(
      "/v1/scene-categories/c/demonstrations",
      demo_with(R"({"type":"P","pose":{"position":[0,1e999,0],"orientation":[1,0,0,0]}})"));
  expect_problem(r, 400);
  CHECK(r.json()["detail"].get<std::string>().find("outside the range of a double") !=
        std::string::npos);
  expect_problem(
      s.post_json(
          "/v1/scene-categories/c/demonstrations",
          demo_with(
              R"({"type":"P","weight":-2,"pose":{"position":[0,1,0],"orientation":[1,0,0,0]}})")),
      422, "/snapshots/1/objects/1/weight");
  expect_problem(
      s.post_json(
          "/v1/scene-categories/c/demonstrations",
          demo_with(
              R"({"type":"P","confidence":1.5,"pose":{"position":[0,1,0],"orientation":[1,0,0,0]}})")),
      422, "/snapshots/1/objects/1/confidence");
}

TEST_CASE("wrong types, missing and unknown fields are 422 with the JSON pointer",
          "[http][bad-input]") {
  TestServer s;
  expect_problem(s.post_json("/v1/scene-categories", R"({"name": 5})"), 422, "/name");
  expect_problem(s.post_json("/v1/scene-categories", R"({})"), 422, "/name");
  expect_problem(s.post_json("/v1/scene-categories", R"([])"), 422, "/");
  expect_problem(s.post_json("/v1/scene-categories", R"({"name":"x","colour":"red"})"), 422,
                 "/colour");
  expect_problem(s.post_json("/v1/scene-categories", R"({"name":"x_sub0"})"), 422, "/name");
  s.post_json("/v1/scene-categories", R"({"name":"c"})");
  expect_problem(
      s.post_json("/v1/scene-categories/c/demonstrations",
                  demo_with(R"({"type":"P","pose":{"position":[0,0,0],"orientation":[0,0,0,0]}})")),
      422, "/snapshots/1/objects/1/pose/orientation");
  expect_problem(
      s.post_json("/v1/scene-categories/c/demonstrations",
                  demo_with(R"({"type":"P","pose":{"position":[0,0],"orientation":[1,0,0,0]}})")),
      422, "/snapshots/1/objects/1/pose/position");
  expect_problem(s.post_json("/v1/scene-categories/c/demonstrations",
                             demo_with(R"({"pose":{"position":[0,0,0],"orientation":[1,0,0,0]}})")),
                 422, "/snapshots/1/objects/1/type");
  expect_problem(s.post_json("/v1/scene-categories/c/demonstrations", demo_with(kGoodObject)), 422,
                 "/snapshots/1/objects/1");  // duplicate (type, id) in a snapshot
  expect_problem(s.post_json("/v1/scene-categories/c/demonstrations", R"({"snapshots":[]})"), 422,
                 "/snapshots");
  expect_problem(s.put_json("/v1/object-types/Cup", R"({"detection_seconds": -1})"), 422,
                 "/detection_seconds");
  expect_problem(s.put_json("/v1/object-types/Cup", R"({"lines_of_sight": [[0,0,0]]})"), 422,
                 "/lines_of_sight/0");
  expect_problem(s.put_json("/v1/object-types/Cup", R"({"bounding_box": [[0,0,0]]})"), 422,
                 "/bounding_box");
  expect_problem(
      s.put_json(
          "/v1/environments/lab",
          R"({"occupancy_grid":{"resolution":0.1,"origin":[0,0],"width":2,"height":1,"cells":[0,101]}})"),
      422, "/occupancy_grid/cells/1");
  expect_problem(
      s.put_json(
          "/v1/environments/lab",
          R"({"occupancy_grid":{"resolution":0,"origin":[0,0],"width":1,"height":1,"cells":[0]}})"),
      422, "/occupancy_grid/resolution");
}

TEST_CASE("a demonstration's elements of the wrong kind are named by their position",
          "[http][bad-input]") {
  TestServer s;
  s.post_json("/v1/scene-categories", R"({"name":"c"})");
  const std::string good = kGoodObject;
  const auto post = [&s](const std::string& body) {
    return s.post_json("/v1/scene-categories/c/demonstrations", body);
  };
  // Objects are taken out of the document as they are parsed; what stays behind keeps its place.
  expect_problem(post(R"({"snapshots":[{"objects":[)" + good + R"(,5]}]})"), 422,
                 "/snapshots/0/objects/1");
  expect_problem(post(R"({"snapshots":[{"objects":[)" + good + R"(,null]}]})"), 422,
                 "/snapshots/0/objects/1");
  expect_problem(
      post(R"({"snapshots":[{"objects":[)" + good + "]},{\"objects\":[[]," + good + "]}]}"), 422,
      "/snapshots/1/objects/0");
  expect_problem(post(R"({"snapshots":[{"objects":{"0":)" + good + "}}]}"), 422,
                 "/snapshots/0/objects");
  expect_problem(post(R"({"snapshots":{"0":{"objects":[)" + good + "]}}}"), 422, "/snapshots");
  expect_problem(post(R"({"snapshots":[{"objects":[)" + good + R"(],"when":1}]})"), 422,
                 "/snapshots/0/when");
  expect_problem(post(R"({"snapshots":[{"objects":[)" + good + R"(]}],"source":7})"), 422,
                 "/source");
  expect_problem(post(R"([{"objects":[)" + good + "]}]"), 422, "/");
  CHECK(s.get("/v1/scene-categories/c").json()["demonstration_count"] == 0);
  // The same elements in their places are stored, in order.
  auto ok = post(R"({"snapshots":[{"objects":[)" + good + "]},{\"objects\":[" + good +
                 R"(]}],"source":"test"})");
  REQUIRE(ok.status == 201);
  CHECK(ok.json()["snapshot_count"] == 2);
  CHECK(ok.json()["source"] == "test");
}

TEST_CASE("a failed request stores nothing", "[http][bad-input]") {
  TestServer s;
  s.post_json("/v1/scene-categories", R"({"name":"c"})");
  // The bad observation is the last of the last snapshot: the first snapshot was valid.
  auto r =
      s.post_json("/v1/scene-categories/c/demonstrations",
                  demo_with(R"({"type":"P","pose":{"position":[0,0,0],"orientation":[0,0,0,0]}})"));
  CHECK(r.status == 422);
  auto c = s.get("/v1/scene-categories/c").json();
  CHECK(c["demonstration_count"] == 0);
  CHECK(c["snapshot_count"] == 0);
  CHECK(s.get("/v1/scene-categories/c/demonstrations").json()["demonstrations"].empty());
  CHECK(s.put_json("/v1/environments/e", R"({"objects":[{"type":"A","pose":{}}]})").status == 422);
  CHECK(s.get("/v1/environments/e").status == 404);
}

TEST_CASE("unknown category is 404, duplicate name 409", "[http][bad-input]") {
  TestServer s;
  expect_problem(s.get("/v1/scene-categories/none"), 404);
  expect_problem(s.post_json("/v1/scene-categories/none/demonstrations", demo_with(kGoodObject)),
                 404);
  s.post_json("/v1/scene-categories", R"({"name":"c"})");
  expect_problem(s.post_json("/v1/scene-categories", R"({"name":"c"})"), 409);
}

TEST_CASE("wrong content type is 415", "[http][bad-input]") {
  TestServer s;
  expect_problem(s.request("POST", "/v1/scene-categories", R"({"name":"c"})", "text/plain"), 415);
  expect_problem(s.request("POST", "/v1/scene-categories", R"({"name":"c"})"), 415);
  CHECK(s.request("POST", "/v1/scene-categories", R"({"name":"c"})",
                  "application/json; charset=utf-8")
            .status == 201);
}

TEST_CASE("a body over the route's limit is 413, and the server keeps serving",
          "[http][bad-input]") {
  TestServer s;
  const std::string big = "{\"name\":\"" + std::string(2u << 20, 'x') + "\"}";
  expect_problem(s.post_json("/v1/scene-categories", big), 413);
  // Chunked upload without Content-Length: the limit is enforced while reading.
  std::string raw =
      "POST /v1/scene-categories HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
      "Transfer-Encoding: chunked\r\n\r\n";
  const std::string chunk(1u << 16, 'y');
  char size[16];
  std::snprintf(size, sizeof size, "%zx\r\n", chunk.size());
  for (int i = 0; i < 20; ++i) raw += size + chunk + "\r\n";
  raw += "0\r\n\r\n";
  const auto reply = raw_exchange(s.port(), raw);
  CHECK(reply.rfind("HTTP/1.1 413", 0) == 0);
  CHECK(s.get("/livez").status == 200);
}

TEST_CASE("10,000-deep nesting is a 400, not a crash", "[http][bad-input]") {
  TestServer s;
  const std::string deep = std::string(10000, '[') + std::string(10000, ']');
  expect_problem(s.post_json("/v1/scene-categories", deep), 400);
  const std::string deep_obj = [] {
    std::string d;
    for (int i = 0; i < 10000; ++i) d += "{\"a\":";
    d += "1";
    for (int i = 0; i < 10000; ++i) d += "}";
    return d;
  }();
  expect_problem(s.put_json("/v1/environments/x", deep_obj), 400);
  CHECK(s.get("/livez").status == 200);
}

TEST_CASE("headers over 8 KB are 431, garbage is 400, and the server survives",
          "[http][bad-input]") {
  TestServer s;
  const std::string big_header =
      "GET /livez HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(9000, 'h') + "\r\n\r\n";
  CHECK(raw_exchange(s.port(), big_header).rfind("HTTP/1.1 431", 0) == 0);
  const auto garbage = raw_exchange(s.port(), "NOT HTTP AT ALL\r\n\r\n");
  CHECK(garbage.rfind("HTTP/1.1 400", 0) == 0);
  // A client that connects and sends nothing does not block others.
  asr::test::raw_exchange(s.port(), "", 200);
  CHECK(s.get("/livez").status == 200);
}

TEST_CASE("path parameters that cannot be names are rejected", "[http][bad-input]") {
  TestServer s;
  expect_problem(s.put_json("/v1/object-types/Cup_sub1", "{}"), 422, "/type");
  expect_problem(s.put_json("/v1/environments/a%0Ab", "{}"), 422, "name");
}
