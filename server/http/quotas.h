#pragma once
// Quotas of the API (README "Security", "The service"): queued jobs overall
// and per token (429), the data folder's size (507 with the reason), and
// whether a live job still uses an asset (DELETE's 409). Submits and asset
// removals hold `mutex()`, so that a check and what it guards are one step.
#include <cstdint>
#include <mutex>
#include <string>

namespace tessera {

class Scheduler;
class JobOwners;

struct QuotaOptions {
  size_t maxQueuedJobs = 1000;         // --max-queued-jobs
  size_t maxQueuedJobsPerToken = 100;  // --max-queued-jobs-per-token
  uint64_t maxStorageBytes = 0;        // --max-storage-gb; 0: no quota
};

class Quotas {
 public:
  Quotas(QuotaOptions options, std::string dataDir, const Scheduler& scheduler, const JobOwners& owners)
      : options_(options), dataDir_(std::move(dataDir)), scheduler_(scheduler), owners_(owners) {}
  std::mutex& mutex() { return mutex_; }
  // Throws ServiceError 429 past either limit (`owner` "" counts overall only).
  void checkQueued(const std::string& owner) const;
  // Throws ServiceError 507 if `moreBytes` would pass the storage quota;
  // `ofWhichOnDisk` of them are in the data folder already (an upload in DATA/tmp).
  void checkStorage(uint64_t moreBytes, const std::string& what, uint64_t ofWhichOnDisk = 0) const;
  // A queued or running job that names this scene or probe id, or "".
  std::string liveJobUsing(const std::string& field, const std::string& id) const;

 private:
  QuotaOptions options_;
  std::string dataDir_;
  const Scheduler& scheduler_;
  const JobOwners& owners_;
  std::mutex mutex_;
};

}  // namespace tessera
