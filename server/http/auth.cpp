#include "auth.h"

#include "token_file.h"

#include <algorithm>
#include <cctype>
#include <random>
#include <sstream>
#include <stdexcept>

namespace tessera {

namespace {

bool constantTimeEquals(const std::string& a, const std::string& b) {
  // The length of a token is no secret worth hiding; its bytes are.
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= (unsigned char)(a[i] ^ b[i]);
  return diff == 0;
}

std::string ownerOf(const std::string& token) {  // FNV-1a: names the token in job records, does not reveal it
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : token) h = (h ^ c) * 1099511628211ull;
  char out[24];
  std::snprintf(out, sizeof out, "t%016llx", (unsigned long long)h);
  return out;
}

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace((unsigned char)s[a])) ++a;
  while (b > a && std::isspace((unsigned char)s[b - 1])) --b;
  return s.substr(a, b - a);
}

}  // namespace

const char* scopeName(Scope scope) {
  switch (scope) {
    case Scope::View: return "view";
    case Scope::Submit: return "submit";
    case Scope::Admin: return "admin";
    default: return "none";
  }
}

namespace {
std::vector<TokenEntry> entriesOf(const std::vector<TokenLine>& lines) {
  std::vector<TokenEntry> out;
  for (const TokenLine& l : lines) {
    TokenEntry e{l.token, Scope::Admin, ownerOf(l.token)};
    if (l.scope == "view") e.scope = Scope::View;
    else if (l.scope == "submit") e.scope = Scope::Submit;
    else if (l.scope == "admin" || l.scope.empty()) e.scope = Scope::Admin;
    else
      throw std::invalid_argument("line " + std::to_string(l.line) + ": unknown scope '" + l.scope +
                                  "' (view, submit or admin)");
    out.push_back(e);
  }
  return out;
}
}  // namespace

std::vector<TokenEntry> parseTokenFile(const std::string& text) { return entriesOf(parseTokenLines(text)); }
std::vector<TokenEntry> loadTokenFile(const std::string& path) { return entriesOf(readTokenFile(path)); }

Scope Credentials::scopeOfToken(const std::string& token, std::string& owner) const {
  Scope found = Scope::None;
  for (const TokenEntry& e : tokens_)  // every line, match or not
    if (constantTimeEquals(token, e.token) && found == Scope::None) {
      found = e.scope;
      owner = e.owner;
    }
  return found;
}

std::string Credentials::bearerToken(const Request& req) {
  const std::string header = trim(req.header("authorization"));
  if (header.size() < 7) return "";
  std::string scheme = header.substr(0, 7);
  std::transform(scheme.begin(), scheme.end(), scheme.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return scheme == "bearer " ? trim(header.substr(7)) : "";
}

std::string Credentials::sessionCookie(const Request& req) {
  for (const auto& [name, value] : req.headers) {
    if (name != "cookie") continue;
    std::istringstream in(value);
    std::string pair;
    while (std::getline(in, pair, ';')) {
      pair = trim(pair);
      const std::string prefix = std::string(kSessionCookie) + "=";
      if (pair.compare(0, prefix.size(), prefix) == 0) return pair.substr(prefix.size());
    }
  }
  return "";
}

Scope Credentials::scopeOf(const Request& req, std::string& owner) const {
  const std::string token = bearerToken(req);
  if (!token.empty()) return scopeOfToken(token, owner);
  const std::string cookie = sessionCookie(req);
  if (cookie.empty()) return Scope::None;
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = sessions_.find(cookie);  // 256 random bits: a map lookup leaks nothing worth a guess
  if (it == sessions_.end() || it->second.expires < std::chrono::steady_clock::now()) return Scope::None;
  owner = it->second.owner;
  return it->second.scope;
}

std::string Credentials::openSession(Scope scope, const std::string& owner) {
  std::random_device random;  // /dev/urandom
  std::string id;
  for (int i = 0; i < 8; ++i) {
    char part[16];
    std::snprintf(part, sizeof part, "%08x", unsigned(random()));
    id += part;
  }
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = sessions_.begin(); it != sessions_.end();)  // expired ones go
    it = it->second.expires < now ? sessions_.erase(it) : std::next(it);
  if (sessions_.size() >= 10000) sessions_.erase(sessions_.begin());
  sessions_[id] = {scope, owner, now + std::chrono::hours(kSessionHours)};
  return id;
}

void Credentials::closeSession(const Request& req) {
  const std::string cookie = sessionCookie(req);
  std::lock_guard<std::mutex> lock(mutex_);
  sessions_.erase(cookie);
}

}  // namespace tessera
