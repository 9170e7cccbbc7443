// What describes the server: /healthz, /metrics (Prometheus text) and the
// OpenAPI document.
#include "routes.h"

#include "http/metrics.h"
#include "jobs/scheduler.h"
#include "openapi/openapi_document.h"
#include "queue/work_queue.h"
#include "route_kit.h"

namespace tessera {

void installMetaRoutes(Router& router, const RouteKinds& kinds, Scheduler& scheduler, WorkQueue& queue,
                       const ApiOptions& options) {
  router.add("GET", "/healthz", kinds.health, [](const Request&, Response& res) { res.setContent("ok\n", "text/plain"); });

  const auto httpMetrics = options.httpMetrics;
  router.add("GET", "/metrics", kinds.view, guarded([&scheduler, &queue, httpMetrics](const Request&, Response& res) {
    res.setContent(prometheusMetrics(scheduler.metrics(), queue.workers(), queue.name()) + queue.metricsText() +
                       (httpMetrics ? httpMetrics() : ""),
                   "text/plain; version=0.0.4");
  }));

  // The OpenAPI document of this API (docs/openapi.yaml, embedded at build time).
  router.add("GET", "/api/v1/openapi.json", kinds.view, [](const Request&, Response& res) {
    res.setContent(std::string(openApiDocument()), "application/json");
  });
}

}  // namespace tessera
