#pragma once
// The farm tile worker: `tessera-worker --server URL --queue redis://HOST:PORT`.
// Reads tasks from the Redis stream as a member of the "workers" consumer
// group, takes over tasks of silent workers (XAUTOCLAIM after the lease),
// renews its own claim while it renders, fetches assets from the server into
// an on-disk cache, and posts results to the results stream.
#include <cstdint>
#include <string>

namespace tessera {

struct FarmWorkerOptions {
  std::string serverUrl;
  std::string redisUrl;
  std::string token;
  std::string cacheDir = "tessera-cache";
  uint64_t cacheBytes = uint64_t(4) << 30;
  int threads = 0;
  double leaseSeconds = 30;
  std::string workerId;  // default host-pid
};

int runFarmWorker(const FarmWorkerOptions& options);

}  // namespace tessera
