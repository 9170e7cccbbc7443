#pragma once
// The REST API of CONTRACT "REST API" on cpp-httplib: thin handlers over the
// asset store, the scheduler and the queue. Errors are
// {"error": {"code", "message"}} with a 4xx/5xx status.
#include <httplib.h>

#include <atomic>
#include <string>

namespace tessera {

class AssetStore;
class Scheduler;
class WorkQueue;
struct JobLimits;

struct ApiOptions {
  std::string token;    // empty: no authentication
  std::string webDir;   // static files for GET /
  size_t maxUploadBytes = size_t(512) << 20;
  size_t maxJsonBytes = size_t(1) << 20;
  // Each open event stream holds one of the HTTP threads (kHttpThreads):
  // past this many, a new stream is refused so that the rest of the API
  // always has threads left.
  int maxEventStreams = 32;
};

constexpr int kHttpThreads = 64;

void installApi(httplib::Server& server, AssetStore& assets, Scheduler& scheduler, WorkQueue& queue,
                const JobLimits& limits, const ApiOptions& options, std::atomic<bool>& stopping);

}  // namespace tessera
