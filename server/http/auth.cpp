#include "server/http/auth.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "server/http/problem.hpp"

namespace asr::server {

namespace {

std::optional<Role> parse_role(const std::string& s) {
  if (s == "read") return Role::Read;
  if (s == "operate") return Role::Operate;
  if (s == "admin") return Role::Admin;
  return std::nullopt;
}

std::optional<Sha256Digest> parse_digest(const std::string& hex) {
  if (hex.size() != 64) return std::nullopt;
  Sha256Digest d{};
  for (std::size_t i = 0; i < 32; ++i) {
    unsigned v = 0;
    for (int k = 0; k < 2; ++k) {
      const char c = hex[2 * i + static_cast<std::size_t>(k)];
      const int n = c >= '0' && c <= '9'   ? c - '0'
                    : c >= 'a' && c <= 'f' ? c - 'a' + 10
                    : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                           : -1;
      if (n < 0) return std::nullopt;
      v = v * 16 + static_cast<unsigned>(n);
    }
    d[i] = static_cast<std::uint8_t>(v);
  }
  return d;
}

// The token the request presents: "Authorization: Bearer T" (the scheme in any case, RFC 9110
// §11.1), or (event streams, which browsers open without headers) the access_token query
// parameter.
std::string presented_token(const HttpRequest& req) {
  const std::string h = req.header("authorization");
  const auto space = h.find(' ');
  if (space != std::string::npos) {
    std::string scheme = h.substr(0, space);
    for (auto& c : scheme) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const auto token = h.find_first_not_of(' ', space);
    if (scheme == "bearer" && token != std::string::npos) return h.substr(token);
  }
  if (const auto* q = req.query_param("access_token")) return *q;
  return "";
}

bool starts_with(const std::string& s, const char* prefix) {
  return s.rfind(prefix, 0) == 0;
}

}  // namespace

const char* role_name(Role r) {
  switch (r) {
    case Role::Read:
      return "read";
    case Role::Operate:
      return "operate";
    case Role::Admin:
      return "admin";
  }
  return "read";
}

Authenticator Authenticator::load(const std::string& file, const std::string& plain_tokens) {
  Authenticator a;
  if (!file.empty()) {
    std::ifstream in(file);
    if (!in) throw std::invalid_argument("cannot read the tokens file '" + file + "'");
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      std::string role, name, hex;
      fields >> role >> name >> hex;
      const auto r = parse_role(role);
      const auto d = parse_digest(hex);
      if (!r || name.empty() || !d)
        throw std::invalid_argument(file + ":" + std::to_string(n) +
                                    ": expected \"read|operate|admin NAME SHA256-HEX\"");
      a.tokens_.push_back({name, *r, *d});
    }
  }
  std::istringstream list(plain_tokens);
  std::string item;
  for (int n = 1; std::getline(list, item, ','); ++n) {
    if (item.empty()) continue;
    const auto colon = item.find(':');
    const auto r = colon == std::string::npos ? std::nullopt : parse_role(item.substr(0, colon));
    if (!r || colon + 1 >= item.size())
      throw std::invalid_argument("ASR_TOKENS entry " + std::to_string(n) +
                                  ": expected ROLE:TOKEN (read, operate or admin)");
    a.tokens_.push_back(
        {std::string(role_name(*r)) + "-" + std::to_string(n), *r, sha256(item.substr(colon + 1))});
  }
  return a;
}

std::optional<Role> Authenticator::required(const std::string& method, const std::string& path,
                                            bool metrics_need_token) {
  if (method == "OPTIONS" || path == "/livez" || path == "/readyz" || path == "/ui" ||
      starts_with(path, "/ui/"))
    return std::nullopt;
  if (path == "/metrics") return metrics_need_token ? std::optional(Role::Read) : std::nullopt;
  if (method == "GET" || method == "HEAD") return Role::Read;
  const bool compute = method == "POST" && (path == "/v1/recognize" || path == "/v1/predict" ||
                                            starts_with(path, "/v1/next-best-view"));
  const bool session = starts_with(path, "/v1/sessions") && method == "POST";
  return compute || session ? Role::Operate : Role::Admin;
}

std::optional<HttpResponse> Authenticator::refuse(const HttpRequest& req,
                                                  bool metrics_need_token) const {
  if (req.query_param("access_token") && !takes_access_token(req.method, req.path))
    return problem(400,
                   "access_token is taken only by event streams (GET /v1/sessions/{id}/events, "
                   "GET /v1/jobs/{id}/events); "
                   "send the token as Authorization: Bearer TOKEN",
                   "access_token", req.path);
  if (!enabled()) return std::nullopt;
  const auto need = required(req.method, req.path, metrics_need_token);
  if (!need) return std::nullopt;
  const std::string token = presented_token(req);
  const ApiToken* match = nullptr;
  if (!token.empty()) {
    const Sha256Digest d = sha256(token);
    for (const auto& t : tokens_) {  // every token compared, in constant time each
      if (equal_in_constant_time(t.digest, d)) match = &t;
    }
  }
  if (!match) {
    HttpResponse r = problem(401,
                             token.empty() ? "this server needs an API token: send "
                                             "Authorization: Bearer TOKEN"
                                           : "the API token is not valid",
                             "Authorization", req.path);
    r.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"asr\"");
    return r;
  }
  if (static_cast<int>(match->role) < static_cast<int>(*need))
    return problem(403,
                   std::string("the token '") + match->name + "' has the role " +
                       role_name(match->role) + "; " + req.method + " " + req.path + " needs " +
                       role_name(*need),
                   "Authorization", req.path);
  return std::nullopt;
}

bool takes_access_token(const std::string& method, const std::string& path) {
  // GET /v1/sessions/{id}/events and GET /v1/jobs/{id}/events
  if (method != "GET" && method != "HEAD") return false;
  const std::string suffix = "/events";
  for (const std::string prefix : {"/v1/sessions/", "/v1/jobs/"}) {
    if (!starts_with(path, prefix.c_str()) || path.size() <= prefix.size() + suffix.size() ||
        path.compare(path.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const auto id = path.substr(prefix.size(), path.size() - prefix.size() - suffix.size());
    return id.find('/') == std::string::npos;
  }
  return false;
}

bool is_loopback_host(const std::string& host) {
  return host == "localhost" || host == "::1" || starts_with(host, "127.");
}

}  // namespace asr::server
