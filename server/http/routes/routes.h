#pragma once
// The API's routes, one file per resource; installApi (http/api.cpp) calls
// each in turn. Scopes, body limits and error mapping: route_kit.h.
#include "http/api.h"

namespace tessera {

struct RouteKinds;
class Router;
class AssetStore;
class Scheduler;
class WorkQueue;
class JobOwners;
class Quotas;
class Credentials;
struct JobLimits;

void installMetaRoutes(Router& router, const RouteKinds& kinds, Scheduler& scheduler, WorkQueue& queue,
                       const ApiOptions& options);
void installSessionRoutes(Router& router, const RouteKinds& kinds, Credentials& credentials);
void installAssetRoutes(Router& router, const RouteKinds& kinds, AssetStore& assets, Quotas& quotas);
void installJobRoutes(Router& router, const RouteKinds& kinds, AssetStore& assets, Scheduler& scheduler,
                      const JobLimits& limits, JobOwners& owners, Quotas& quotas);
void installEventRoutes(Router& router, const RouteKinds& kinds, Scheduler& scheduler);
void installWorkerRoutes(Router& router, const RouteKinds& kinds, WorkQueue& queue);
// Last: its pattern (/NAME) also matches /healthz and /metrics.
void installPageRoutes(Router& router, const RouteKinds& kinds, const ApiOptions& options);

}  // namespace tessera
