#pragma once
// What every route file shares, so that it is decided in one place: the
// kinds of route (the scope each needs, its body limit and pool; the Router
// enforces them before a handler runs) and how a handler's exceptions become
// {"error": {"code", "message"}} answers.
#include <cstring>
#include <string>

#include <nlohmann/json.hpp>

#include "http/api.h"
#include "http/reply.h"
#include "http/router.h"
#include "service_error.h"
#include "storage/files.h"

namespace tessera {

using json = nlohmann::json;

struct RouteKinds {
  RouteOptions open;        // the page, the session: no token
  RouteOptions view;        // reads
  RouteOptions admin;       // the workers list
  RouteOptions upload;      // scenes and probes: large bodies, on the upload pool
  RouteOptions submitJson;  // a job description
  RouteOptions submit;      // deletes and cancels
  RouteOptions health;      // /healthz, on the event loop

  // Uploads are streamed into `uploadDir` (the asset store's) as they arrive.
  RouteKinds(const ApiOptions& options, const std::string& uploadDir);
};

// Runs a handler, turning ServiceError and anything unexpected into JSON errors.
template <class F>
Handler guarded(F f) {
  return [f](const Request& req, Response& res) {
    try {
      f(req, res);
    } catch (const ServiceError& e) {
      res = Response{};
      sendError(res, e.status(), e.code(), e.what());
    } catch (const StorageError& e) {
      // Nothing of the request was kept (writes are atomic, half-made
      // uploads removed); the client may send it again once there is room.
      res = Response{};
      sendError(res, 507, "storage",
                std::string("the server's data disk refuses writes (") + std::strerror(e.error()) +
                    "): nothing of this request was stored; free space there and send it again");
    } catch (const std::exception& e) {
      res = Response{};
      sendError(res, 500, "internal", e.what());
    }
  };
}

}  // namespace tessera
