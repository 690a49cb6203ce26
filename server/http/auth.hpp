#pragma once
// API tokens and roles: `read` (GET), `operate` (recognize, predict, next-best-view, sessions)
// and `admin` (imports, models, object types, categories, environments, deletes), each role
// including the ones before it. Tokens are kept as SHA-256 digests and compared in constant
// time. Without tokens every request is let through (the server then listens on loopback only,
// unless started --insecure).
#include <optional>
#include <string>
#include <vector>

#include "server/http/digest.hpp"
#include "server/http/http_server.hpp"

namespace asr::server {

enum class Role { Read = 1, Operate = 2, Admin = 3 };
const char* role_name(Role r);

struct ApiToken {
  std::string name;
  Role role = Role::Read;
  Sha256Digest digest{};
};

class Authenticator {
 public:
  Authenticator() = default;
  // Tokens from a file (lines "ROLE NAME SHA256-HEX", '#' comments; `asr-server hash-token`
  // prints the digest) and from ASR_TOKENS-style text ("ROLE:TOKEN,ROLE:TOKEN", plain tokens,
  // hashed here). Throws std::invalid_argument naming the bad line.
  static Authenticator load(const std::string& file, const std::string& plain_tokens);

  bool enabled() const { return !tokens_.empty(); }
  const std::vector<ApiToken>& tokens() const { return tokens_; }
  // The role `method path` needs; nullopt = open (health, the viewer's files, preflights).
  static std::optional<Role> required(const std::string& method, const std::string& path,
                                      bool metrics_need_token);
  // nullopt = let through; otherwise the 401 or 403 problem to answer.
  std::optional<HttpResponse> refuse(const HttpRequest& req, bool metrics_need_token) const;

 private:
  std::vector<ApiToken> tokens_;
};

// Whether `host` only reaches this machine (127.0.0.0/8, ::1, localhost).
// The one route that takes a token in its query (access_token): event streams.
bool takes_access_token(const std::string& method, const std::string& path);

bool is_loopback_host(const std::string& host);

}  // namespace asr::server
