#include "guard.h"

#include "origin.h"
#include "reply.h"

namespace tessera {

namespace {
bool changesState(const std::string& method) { return method != "GET" && method != "HEAD" && method != "OPTIONS"; }
}  // namespace

bool ApiGate::admit(Request& req, const Route& route, Response& refusal) const {
  const std::string host = req.header("host");
  if (req.hasHeader("host") && !hostAllowed(host, publicHosts_)) {
    sendError(refusal, 403, "host_not_allowed",
              "Host '" + host + "' is not a name of this server: use a loopback name or an IP address, or start the "
              "server with --public-host NAME (a defence against DNS rebinding)");
    return false;
  }
  if (changesState(req.method) && req.hasHeader("origin") && !sameOrigin(req.header("origin"), host)) {
    sendError(refusal, 403, "cross_origin",
              "a " + req.method + " from origin '" + req.header("origin") +
                  "' is refused: only this server's own page may change things here");
    return false;
  }
  const bool hasBody = req.hasHeader("transfer-encoding") ||
                       (req.hasHeader("content-length") && req.header("content-length") != "0");
  if (route.options.jsonBody && hasBody && req.mediaType() != "application/json") {
    sendError(refusal, 415, "unsupported_media_type",
              "this endpoint takes Content-Type: application/json (the body was sent as '" + req.header("content-type") + "')");
    return false;
  }
  if (!credentials_.enabled()) {
    req.scope = Scope::Admin;  // the loopback default: whoever reaches the port
    return true;
  }
  req.scope = credentials_.scopeOf(req, req.owner);
  if (route.options.scope == Scope::None || req.scope >= route.options.scope) return true;
  if (req.scope == Scope::None) {
    sendError(refusal, 401, "unauthorized", "missing or wrong bearer token");
    refusal.setHeader("WWW-Authenticate", "Bearer");
  } else {
    sendError(refusal, 403, "forbidden",
              std::string("this token's scope is '") + scopeName(req.scope) + "'; " + req.method + " " + req.path +
                  " needs '" + scopeName(route.options.scope) + "'");
  }
  return false;
}

void ApiGate::decorate(const Request&, Response& res) const {
  res.setHeader("X-Content-Type-Options", "nosniff");
  res.setHeader("X-Frame-Options", "DENY");
  if (res.contentType.rfind("text/html", 0) == 0)
    res.setHeader("Content-Security-Policy",
                  "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; "
                  "connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'");
  else
    res.setHeader("Content-Security-Policy", "default-src 'none'; frame-ancestors 'none'; sandbox");
  res.setHeader("Referrer-Policy", "no-referrer");
}

}  // namespace tessera
