#include "reply.h"

namespace tessera {

void sendJson(Response& res, int status, const nlohmann::json& body) {
  res.status = status;
  // Messages may quote client bytes (a file name, a parse error's "last read"):
  // invalid UTF-8 becomes U+FFFD instead of a throw that turns a 4xx into a 500.
  res.setContent(body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), "application/json");
}

void sendError(Response& res, int status, const std::string& code, const std::string& message) {
  sendJson(res, status, {{"error", {{"code", code}, {"message", message}}}});
}

}  // namespace tessera
