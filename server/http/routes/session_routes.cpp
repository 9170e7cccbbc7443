// The page's session: a bearer token once, then an HttpOnly cookie.
#include "routes.h"

#include "http/auth.h"
#include "route_kit.h"

namespace tessera {

namespace {

std::string sessionCookie(const std::string& value, int maxAgeSeconds) {
  return std::string(kSessionCookie) + "=" + value + "; HttpOnly; SameSite=Strict; Path=/; Max-Age=" +
         std::to_string(maxAgeSeconds);
}

}  // namespace

void installSessionRoutes(Router& router, const RouteKinds& kinds, Credentials& credentials) {
  router.add("POST", "/api/v1/session", kinds.open, guarded([&credentials](const Request& req, Response& res) {
    if (!credentials.enabled()) {
      sendJson(res, 200, {{"scope", "admin"}, {"token_required", false}});
      return;
    }
    std::string owner;
    const Scope scope = credentials.scopeOfToken(Credentials::bearerToken(req), owner);
    if (scope == Scope::None) {
      res.setHeader("WWW-Authenticate", "Bearer");
      throw ServiceError(401, "unauthorized", "missing or wrong bearer token");
    }
    res.setHeader("Set-Cookie", sessionCookie(credentials.openSession(scope, owner), Credentials::kSessionHours * 3600));
    res.setHeader("Cache-Control", "no-store");
    sendJson(res, 200, {{"scope", scopeName(scope)}, {"token_required", true}});
  }));
  router.add("GET", "/api/v1/session", kinds.open, guarded([&credentials](const Request& req, Response& res) {
    sendJson(res, 200, {{"scope", scopeName(req.scope)}, {"token_required", credentials.enabled()}});
  }));
  router.add("DELETE", "/api/v1/session", kinds.open, guarded([&credentials](const Request& req, Response& res) {
    credentials.closeSession(req);
    res.setHeader("Set-Cookie", sessionCookie("", 0));
    sendJson(res, 200, {{"scope", "none"}, {"token_required", credentials.enabled()}});
  }));
}

}  // namespace tessera
