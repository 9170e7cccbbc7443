// The workers the queue knows (admin only), and where more can join.
#include "routes.h"

#include "http/json_views.h"
#include "queue/work_queue.h"
#include "route_kit.h"

namespace tessera {

void installWorkerRoutes(Router& router, const RouteKinds& kinds, WorkQueue& queue) {
  router.add("GET", "/api/v1/workers", kinds.admin, guarded([&queue](const Request&, Response& res) {
    json list = json::array();
    for (const WorkerInfo& w : queue.workers())
      list.push_back(toJson(w));
    json answer = {{"queue", queue.name()}, {"workers", list}};
    // What a farm worker started with only --server joins (tessera-worker asks here).
    if (!queue.url().empty()) answer["queue_url"] = queue.url();
    sendJson(res, 200, answer);
  }));
}

}  // namespace tessera
