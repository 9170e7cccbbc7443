#include "api.h"

#include "storage/asset_store.h"

#include "routes/route_kit.h"
#include "routes/routes.h"

namespace tessera {

void installApi(Router& router, AssetStore& assets, Scheduler& scheduler, WorkQueue& queue, const JobLimits& limits,
                const ApiOptions& options, Credentials& credentials, JobOwners& owners, Quotas& quotas) {
  const RouteKinds kinds(options, assets.uploadDir());
  installMetaRoutes(router, kinds, scheduler, queue, options);
  installSessionRoutes(router, kinds, credentials);
  installAssetRoutes(router, kinds, assets, quotas);
  installJobRoutes(router, kinds, assets, scheduler, limits, owners, quotas);
  installEventRoutes(router, kinds, scheduler);
  installWorkerRoutes(router, kinds, queue);
  installPageRoutes(router, kinds, options);
}

}  // namespace tessera
