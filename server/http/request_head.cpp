#include "request_head.h"

#include <algorithm>
#include <cctype>
#include <limits>

#include "url.h"

namespace tessera {

namespace http = boost::beast::http;

namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}
}  // namespace

void limitRequestParser(RequestParser& parser, const HttpLimits& limits) {
  parser.header_limit(uint32_t(std::min<size_t>(limits.maxHeaderBytes, UINT32_MAX)));
  // The route's limit is set once the route is known. Not boost::none: Beast
  // 1.74 compares the length with the optional, and any length exceeds none.
  parser.body_limit(std::numeric_limits<std::uint64_t>::max());
}

std::optional<HeadRefusal> readRequestHead(const RequestParser& parser, boost::beast::error_code ec,
                                           const HttpLimits& limits, Request& req) {
  if (ec == http::error::header_limit)
    return HeadRefusal{431, "headers_too_large",
                       "the request's headers are larger than " + std::to_string(limits.maxHeaderBytes) + " bytes", true};
  if (ec == http::error::bad_content_length)
    return HeadRefusal{400, "bad_request", "ambiguous framing: a Content-Length that is invalid, repeated with another "
                                           "value, or sent together with Transfer-Encoding"};
  if (ec == http::error::bad_transfer_encoding)
    return HeadRefusal{400, "bad_request", "ambiguous framing: Transfer-Encoding repeated or sent with Content-Length"};
  if (ec) return HeadRefusal{400, "bad_request", "malformed HTTP request (" + ec.message() + ")"};

  const auto& h = parser.get();
  size_t count = 0;
  for (const auto& field : h) {
    if (++count > limits.maxHeaderCount)
      return HeadRefusal{431, "headers_too_large",
                         "the request has more than " + std::to_string(limits.maxHeaderCount) + " header lines", true};
    req.headers.emplace_back(lower(std::string(field.name_string())), std::string(field.value()));
  }
  req.method = std::string(h.method_string());
  req.target = std::string(h.target());
  if (req.target.empty() || req.target[0] != '/')
    return HeadRefusal{400, "bad_request", "the request target must be a path starting with '/'"};
  splitTarget(req.target, req.path, req.query);

  // Framing: Beast refuses Content-Length with chunked and repeated lengths;
  // a Transfer-Encoding that does not end in chunked leaves the body's end
  // unknown (RFC 9112 6.3), and any Transfer-Encoding beside a
  // Content-Length is ambiguous whatever their order.
  const bool te = req.hasHeader("transfer-encoding"), cl = req.hasHeader("content-length");
  if (te && cl) return HeadRefusal{400, "bad_request", "ambiguous framing: both Content-Length and Transfer-Encoding"};
  if (te && !parser.chunked())
    return HeadRefusal{400, "bad_request", "Transfer-Encoding must be chunked (and only chunked) on a request"};
  return std::nullopt;
}

HeadRefusal bodyTooLarge(const RouteOptions& route) {
  return HeadRefusal{413, "too_large",
                     route.tooLargeMessage.empty() ? "the request body is larger than the " +
                                                         std::to_string(route.maxBodyBytes) + " bytes this endpoint accepts"
                                                   : route.tooLargeMessage,
                     true};
}

std::optional<HeadRefusal> checkBodyLength(const RequestParser& parser, const RouteOptions& route) {
  const auto length = parser.content_length();
  if (length && *length > route.maxBodyBytes) return bodyTooLarge(route);
  return std::nullopt;
}

}  // namespace tessera
