// A request's bytes as a server connection reads them (server/http/connection.cpp):
// Beast's parser under the server's default HttpLimits, the head's checks
// before routing (request_head.h), the route, the API's gate (Host, Origin,
// media type, credentials), the declared and the read body under the
// route's limit, and the Range header of the answer. Whatever it refuses must be one of its own answers.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <boost/asio/buffer.hpp>

#include "http/guard.h"
#include "http/range.h"
#include "http/request_head.h"
#include "http/router.h"

namespace {

namespace http = boost::beast::http;

tessera::RouteOptions options(size_t maxBodyBytes, tessera::Scope scope, bool jsonBody = false) {
  tessera::RouteOptions o;
  o.maxBodyBytes = maxBodyBytes;
  o.scope = scope;
  o.jsonBody = jsonBody;
  return o;
}

// Routes of each kind the API has: open, token-scoped, JSON bodies, a large body.
tessera::Router makeRouter() {
  tessera::Router r;
  const auto none = [](const tessera::Request&, tessera::Response&) {};
  r.add("GET", "/healthz", {}, none);
  r.add("GET", "/api/v1/jobs/([0-9a-f]+)/image\\.png", options(64 << 10, tessera::Scope::View), none);
  r.add("POST", "/api/v1/jobs", options(64 << 10, tessera::Scope::Submit, true), none);
  r.add("POST", "/api/v1/scenes", options(size_t(1) << 20, tessera::Scope::Submit), none);
  return r;
}

struct Server {
  tessera::HttpLimits limits;
  tessera::Router router = makeRouter();
  tessera::Credentials credentials{{{"fuzz-token", tessera::Scope::Submit, "fuzzer"}}};
  tessera::ApiGate gate{credentials, {"render.example.org"}};
};

// Feeds the parser until `done` holds; false when the bytes end first (the
// client stopped sending: the server waits, then drops it) or ec is set.
template <typename Done>
bool feed(tessera::RequestParser& parser, const uint8_t* data, size_t size, size_t& used,
          boost::beast::error_code& ec, Done done) {
  while (!done()) {
    const size_t n = parser.put(boost::asio::buffer(data + used, size - used), ec);
    used += n;
    if (ec == http::error::need_more) {  // Beast takes whole lines: what is left is all there is
      ec = {};
      if (n == 0) return false;
      continue;
    }
    if (ec) return false;
    if (n == 0) return false;
  }
  return true;
}

void checkRange(const std::string& header, size_t size) {
  tessera::ByteRange range;
  if (tessera::parseRange(header, size, range) == tessera::RangeKind::One &&
      (range.first > range.last || range.last >= size))
    std::abort();  // the answer would read past the body
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const Server server;
  tessera::RequestParser parser;
  tessera::limitRequestParser(parser, server.limits);
  boost::beast::error_code ec;
  size_t used = 0;
  if (!feed(parser, data, size, used, ec, [&] { return parser.is_header_done(); }) && !ec) return 0;

  tessera::Request req;
  if (const auto refusal = tessera::readRequestHead(parser, ec, server.limits, req)) {
    if (refusal->status != 400 && refusal->status != 431) std::abort();
    return 0;
  }
  (void)req.mediaType();
  const tessera::Router::Match m = server.router.match(req.method, req.path);
  if (!m.route) return 0;
  req.matches = m.groups;
  tessera::Response refusal;
  if (!server.gate.admit(req, *m.route, refusal)) {
    if (refusal.status < 400 || refusal.status > 415) std::abort();
    return 0;
  }
  if (const auto tooLarge = tessera::checkBodyLength(parser, m.route->options)) {
    if (tooLarge->status != 413) std::abort();
    return 0;
  }
  if (!parser.is_done()) {
    parser.body_limit(m.route->options.maxBodyBytes);
    if (!feed(parser, data, size, used, ec, [&] { return parser.is_done(); })) return 0;
    req.body = parser.get().body();
    if (req.body.size() > m.route->options.maxBodyBytes) std::abort();
  }
  checkRange(req.header("range"), 1000);
  checkRange(req.header("range"), req.body.size());
  return 0;
}
