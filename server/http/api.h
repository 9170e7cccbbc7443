#pragma once
// The REST API of CONTRACT "REST API": thin handlers over the asset store,
// the scheduler and the queue, registered on a Router with what each route
// allows (body size, scope, JSON only, the pool it runs on). Errors are
// {"error": {"code", "message"}} with a 4xx/5xx status. The routes are in
// routes/, one file per resource; route_kit.h holds the route kinds and the
// error mapping they share.
#include <functional>
#include <string>

#include "auth.h"
#include "router.h"
#include "sse.h"

namespace tessera {

class AssetStore;
class Scheduler;
class WorkQueue;
class JobOwners;
class Quotas;
struct JobLimits;

struct ApiOptions {
  std::string webDir;  // static files for GET /
  size_t maxUploadBytes = size_t(512) << 20;
  size_t maxJsonBytes = size_t(1) << 20;
  std::function<std::string()> httpMetrics;  // the HTTP layer's lines of /metrics
};

void installApi(Router& router, AssetStore& assets, Scheduler& scheduler, WorkQueue& queue, const JobLimits& limits,
                const ApiOptions& options, Credentials& credentials, JobOwners& owners, Quotas& quotas);

// What an event stream sends: the job's events from `next` on, as SSE text.
EventStreams::Fetch eventFetcher(Scheduler& scheduler);

}  // namespace tessera
