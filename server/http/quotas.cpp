#include "quotas.h"

#include <algorithm>
#include <filesystem>

#include "job_owners.h"
#include "jobs/scheduler.h"
#include "service_error.h"

namespace tessera {

namespace {
bool live(const JobStatus& job) { return !isTerminal(job.state); }

uint64_t folderBytes(const std::string& dir) {
  uint64_t total = 0;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, std::filesystem::directory_options::skip_permission_denied, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    std::error_code sizeError;
    if (it->is_regular_file(sizeError)) {
      const auto size = it->file_size(sizeError);
      if (!sizeError) total += size;
    }
  }
  return total;
}
}  // namespace

void Quotas::checkQueued(const std::string& owner) const {
  size_t all = 0, mine = 0;
  for (const JobStatus& job : scheduler_.list()) {
    if (job.state != JobState::Queued) continue;
    ++all;
    if (!owner.empty() && owners_.owner(job.id) == owner) ++mine;
  }
  if (all >= options_.maxQueuedJobs)
    throw ServiceError(429, "too_many_jobs", std::to_string(all) + " jobs are queued, the server's limit (--max-queued-jobs " +
                                                 std::to_string(options_.maxQueuedJobs) + "): submit again once some have started");
  if (!owner.empty() && mine >= options_.maxQueuedJobsPerToken)
    throw ServiceError(429, "too_many_jobs", "this token has " + std::to_string(mine) +
                                                 " jobs queued, its limit (--max-queued-jobs-per-token " +
                                                 std::to_string(options_.maxQueuedJobsPerToken) + ")");
}

void Quotas::checkStorage(uint64_t moreBytes, const std::string& what, uint64_t ofWhichOnDisk) const {
  if (options_.maxStorageBytes == 0) return;
  const uint64_t counted = folderBytes(dataDir_);
  const uint64_t used = counted - std::min(counted, ofWhichOnDisk);
  if (used + moreBytes <= options_.maxStorageBytes) return;
  auto mb = [](uint64_t b) { return std::to_string((b + (1 << 20) - 1) >> 20) + " MB"; };
  throw ServiceError(507, "quota",
                     what + " needs about " + mb(moreBytes) + ", and the data folder holds " + mb(used) + " of its " +
                         mb(options_.maxStorageBytes) + " quota (--max-storage-gb): delete scenes, probes or jobs first");
}

std::string Quotas::liveJobUsing(const std::string& field, const std::string& id) const {
  for (const JobStatus& job : scheduler_.list())
    if (live(job) && (field == "scene" ? job.spec.scene : job.spec.probe) == id) return job.id;
  return "";
}

}  // namespace tessera
