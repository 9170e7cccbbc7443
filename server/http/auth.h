#pragma once
// Credentials (README "Security"): bearer tokens from --token-file, each with
// a scope (view < submit < admin), and the page's sessions: a token
// exchanged once for an HttpOnly, SameSite=Strict cookie, so that no token
// sits in a URL. Tokens are compared in constant time, against every line.
#include <chrono>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "request.h"

namespace tessera {

struct TokenEntry {
  std::string token;
  Scope scope = Scope::Admin;
  std::string owner;  // who: jobs remember it (a hash of the token, never the token)
};

// "TOKEN [view|submit|admin]" a line; "#" starts a comment; a line with only
// a token is admin (the single-token files of before scopes). Throws
// std::invalid_argument naming the line.
std::vector<TokenEntry> parseTokenFile(const std::string& text);
// The same, read from a file (proto/token_file.h: the one reader of the format).
std::vector<TokenEntry> loadTokenFile(const std::string& path);
const char* scopeName(Scope scope);

constexpr const char* kSessionCookie = "tessera_session";

class Credentials {
 public:
  explicit Credentials(std::vector<TokenEntry> tokens) : tokens_(std::move(tokens)) {}
  bool enabled() const { return !tokens_.empty(); }
  // The scope of a token (None if it is no token of the file).
  Scope scopeOfToken(const std::string& token, std::string& owner) const;
  // From `Authorization: Bearer TOKEN` (the scheme in any case) or the session cookie.
  Scope scopeOf(const Request& req, std::string& owner) const;
  // The bearer token of a request, "" if none.
  static std::string bearerToken(const Request& req);
  // A new session's cookie value; sessions last kSessionHours.
  std::string openSession(Scope scope, const std::string& owner);
  void closeSession(const Request& req);

  static constexpr int kSessionHours = 12;

 private:
  struct Session {
    Scope scope;
    std::string owner;
    std::chrono::steady_clock::time_point expires;
  };
  static std::string sessionCookie(const Request& req);
  std::vector<TokenEntry> tokens_;
  mutable std::mutex mutex_;
  std::map<std::string, Session> sessions_;
};

}  // namespace tessera
