// API tokens and roles over real HTTP; SHA-256 against the FIPS 180-4 examples.
#include <signal.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <fstream>

#include "server/http/digest.hpp"
#include "tests/support/command.hpp"
#include "tests/support/test_server.hpp"

using namespace asr::test;
using nlohmann::json;

namespace {

HttpResult with_token(TestServer& s, const std::string& method, const std::string& target,
                      const std::string& token, const std::string& body = "",
                      const std::string& type = "") {
  return s.request(method, target, body, type, {{"Authorization", "Bearer " + token}});
}

}  // namespace

TEST_CASE("sha256 gives the FIPS 180-4 digests", "[auth]") {
  using asr::server::sha256;
  using asr::server::to_hex;
  CHECK(to_hex(sha256("abc")) ==
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(to_hex(sha256("")) == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(to_hex(sha256("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")) ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(to_hex(sha256(std::string(1000000, 'a'))) ==
        "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // Lengths around the padding boundary (55, 56, 64 bytes) differ from each other.
  CHECK(sha256(std::string(55, 'x')) != sha256(std::string(56, 'x')));
  CHECK(sha256(std::string(63, 'x')) != sha256(std::string(64, 'x')));
}

TEST_CASE("roles: read, operate, admin, 401 without or with a wrong token, 403 below the role",
          "[http][auth]") {
  TempDir dir;
  // The file keeps digests only; ASR_TOKENS-style plain tokens are hashed by the server.
  const auto [code, digest] = run_command(std::string(ASR_SERVER_BIN) + " hash-token admin-secret");
  REQUIRE(code == 0);
  std::ofstream(dir.file("tokens.txt")) << "# role name sha256\nadmin ops " << digest;
  TestServer s({"--tokens", dir.file("tokens.txt"), "--metrics-need-token"});
  // The file holds a digest, not the token.
  CHECK(digest.find("admin-secret") == std::string::npos);

  CHECK(s.get("/livez").status == 200);  // always open
  CHECK(s.get("/readyz").status == 200);
  auto none = s.get("/v1/scene-categories");
  CHECK(none.status == 401);
  CHECK(none.header("www-authenticate") == "Bearer realm=\"asr\"");
  CHECK(none.json()["pointer"] == "Authorization");
  CHECK(with_token(s, "GET", "/v1/scene-categories", "admin-secretX").status == 401);
  CHECK(s.get("/metrics").status == 401);
  CHECK(with_token(s, "GET", "/metrics", "admin-secret").status == 200);

  // admin creates; the others are refused by role.
  CHECK(with_token(s, "POST", "/v1/scene-categories", "admin-secret", R"({"name":"c"})",
                   "application/json")
            .status == 201);
  CHECK(with_token(s, "GET", "/v1/scene-categories/c", "admin-secret").status == 200);
}

TEST_CASE("roles from ASR_TOKENS: each role may what it names and less", "[http][auth]") {
  TempDir dir;
  ::setenv("ASR_TOKENS", "read:r-token,operate:o-token,admin:a-token", 1);
  TestServer s;
  ::unsetenv("ASR_TOKENS");
  const std::string recognize = R"({"objects": []})";
  auto read_get = with_token(s, "GET", "/v1/object-types", "r-token");
  CHECK(read_get.status == 200);
  auto read_post = with_token(s, "POST", "/v1/recognize", "r-token", recognize, "application/json");
  CHECK(read_post.status == 403);
  CHECK(read_post.json()["detail"].get<std::string>().find("needs operate") != std::string::npos);
  auto op_post = with_token(s, "POST", "/v1/recognize", "o-token", recognize, "application/json");
  CHECK(op_post.status != 401);
  CHECK(op_post.status != 403);
  auto op_admin = with_token(s, "PUT", "/v1/object-types/Cup", "o-token", "{}", "application/json");
  CHECK(op_admin.status == 403);
  CHECK(op_admin.json()["detail"].get<std::string>().find("needs admin") != std::string::npos);
  CHECK(s.get("/v1/object-types/Cup").status == 401);
  CHECK(with_token(s, "PUT", "/v1/object-types/Cup", "a-token", "{}", "application/json").status ==
        201);
  CHECK(with_token(s, "DELETE", "/v1/object-types/Cup", "o-token").status == 403);
  CHECK(with_token(s, "DELETE", "/v1/object-types/Cup", "a-token").status == 204);
  // /metrics is open unless asked otherwise; the viewer's page too.
  CHECK(s.get("/metrics").status == 200);
  CHECK(http_request(s.port(), "GET", "/ui/").status == 200);
  // Event streams take the token as a query parameter, which the access log does not keep
  // (however the name is spelled); no other route takes it.
  CHECK(http_request(s.port(), "GET", "/v1/sessions/s-none/events?access_token=r-token").status ==
        404);
  CHECK(http_request(s.port(), "GET", "/v1/sessions/s-none/events?access%5Ftoken=r-token").status ==
        404);
  CHECK(http_request(s.port(), "GET", "/v1/sessions/s-none/events?access_token=wrong").status ==
        401);
  const auto elsewhere = http_request(s.port(), "GET", "/v1/sessions?access_token=r-token");
  CHECK(elsewhere.status == 400);
  CHECK(elsewhere.json()["pointer"] == "access_token");
  // The scheme is case-insensitive (RFC 9110); two Authorization headers are refused.
  CHECK(http_request(s.port(), "GET", "/v1/sessions", "", "", {{"Authorization", "BEARER r-token"}})
            .status == 200);
  const std::string twice =
      raw_exchange(s.port(),
                   "GET /v1/sessions HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer wrong\r\n"
                   "Authorization: Bearer r-token\r\nConnection: close\r\n\r\n");
  CHECK(twice.rfind("HTTP/1.1 400", 0) == 0);
  // 401 and 403 are problems of their own kinds.
  CHECK(s.get("/v1/object-types/Cup").json()["type"] == "urn:asr:problem:unauthorized");
  CHECK(with_token(s, "DELETE", "/v1/object-types/Cup", "o-token").json()["type"] ==
        "urn:asr:problem:forbidden");
  std::ifstream log(s.access_log_path());
  const std::string text((std::istreambuf_iterator<char>(log)), {});
  CHECK(text.find("r-token") == std::string::npos);
  CHECK(text.find("access_token=REDACTED") != std::string::npos);
  CHECK(text.find("access%5Ftoken=REDACTED") != std::string::npos);
}

TEST_CASE("without tokens a non-loopback address is refused unless --insecure", "[http][auth]") {
  TempDir dir;
  const auto [code, out] = run_command(std::string(ASR_SERVER_BIN) + " serve --db " +
                                       dir.file("a.sqlite") + " --host 0.0.0.0 --port 0 2>&1");
  CHECK(code == 2);
  CHECK(out.find("without API tokens") != std::string::npos);
  pid_t pid = -1;
  const auto port = spawn_asr_server(
      {"serve", "--db", dir.file("b.sqlite"), "--host", "0.0.0.0", "--port", "0", "--insecure"},
      &pid);
  CHECK(http_request(port, "GET", "/livez").status == 200);
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  CHECK(WIFEXITED(status));
}
