#pragma once
// A request's head as the connection reads it, apart from the socket so that
// the fuzz target (tests/fuzz/fuzz_http_request.cpp) parses bytes exactly as
// the server does: Beast's parser under HttpLimits, then the header count,
// the target and the framing checks that come before routing, and the
// body's declared length against its route's limit.
#include <cstdint>
#include <optional>
#include <string>

#include <boost/beast/http.hpp>

#include "limits.h"
#include "request.h"
#include "router.h"

namespace tessera {

using RequestParser = boost::beast::http::request_parser<boost::beast::http::string_body>;

// The limits a new request's parser gets before its route is known (the
// route's body limit is set before its body is read).
void limitRequestParser(RequestParser& parser, const HttpLimits& limits);

// Why a request is refused before routing. `limit`: one of HttpLimits was
// passed (the server counts those).
struct HeadRefusal {
  int status;
  std::string code, message;
  bool limit = false;
};

// After the parser read the head with error `ec` (the client's going away
// is the caller's to handle first): fills req's headers (names lower case),
// method, target, path and query, or says why the request is refused.
std::optional<HeadRefusal> readRequestHead(const RequestParser& parser, boost::beast::error_code ec,
                                           const HttpLimits& limits, Request& req);

// The 413 for a body past the route's limit.
HeadRefusal bodyTooLarge(const RouteOptions& route);
// Before any of the body is read: its Content-Length past the route's limit
// (the parser would reserve that much for it).
std::optional<HeadRefusal> checkBodyLength(const RequestParser& parser, const RouteOptions& route);

}  // namespace tessera
