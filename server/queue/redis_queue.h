#pragma once
// The farm backend: tasks on a Redis stream read by a consumer group of
// workers on any number of hosts; results on a second stream the server
// consumes. The scheduler is the same one the embedded backend serves.
//
// - Window: at most two tasks per connected worker thread sit in Redis, so a
//   new job's first pass is not stuck behind another job's last one.
// - Leases: workers renew their claims while rendering; a dead or paused
//   worker's task is taken over by another with XAUTOCLAIM after the lease.
//   Tasks are therefore never "lost" here; a late result is a duplicate.
// - A task entry is XACKed and deleted only after its result is stored, so
//   Redis memory stays flat.
// - Redis holds only work in flight: on start, and after a lost connection,
//   the streams are recreated and the scheduler hands the tasks out again.
// - One server per Redis: a server claims the key tessera:server (its host
//   and data folder, renewed every half second, lapsing after 3 s). A second
//   server waits, and says so in its log, instead of deleting the first
//   one's streams and reading its results. The same server restarted on the
//   same folder takes its claim back at once.
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <thread>

#include "redis_wire.h"
#include "work_queue.h"

namespace tessera {

struct RedisQueueOptions {
  redis::Address address;
  double leaseSeconds = 30;
  int tasksPerThread = 3;  // enough to hide a Redis round trip behind each task
  std::string owner;       // this server's host and data folder: its claim on the Redis
};

class RedisQueue : public WorkQueue {
 public:
  explicit RedisQueue(RedisQueueOptions options);
  ~RedisQueue() override;

  void start(Listener* listener) override;
  void stop() override;
  size_t freeSlots() const override;
  bool submit(const proto::RenderTask& task) override;
  void cancelJob(const std::string& jobId) override;
  std::vector<WorkerInfo> workers() const override;
  std::string name() const override { return "redis"; }
  std::string url() const override;
  std::string metricsText() const override;

  struct Stats {
    uint64_t reclaimed = 0;       // tasks workers took over after a lease expired (from heartbeats)
    size_t streamLength = 0;      // entries in the task stream
    std::map<std::string, uint64_t> pendingPerWorker;
  };
  Stats stats() const;

 private:
  struct Outstanding {
    std::string entryId, jobId;
  };
  void resetStreams(redis::Connection& c);
  // Takes or renews the claim; false (with a line in the log now and then)
  // while another server holds it.
  bool claim(redis::Connection& c, bool renewing);
  static std::string runIdOf(redis::Connection& c);
  void resultLoop();
  void monitorLoop();
  void acknowledge(redis::Connection& c, const std::string& taskEntry);

  RedisQueueOptions options_;
  Listener* listener_ = nullptr;
  mutable std::mutex mutex_;
  std::unique_ptr<redis::Connection> commands_;  // submit / cancel, under mutex_
  std::map<std::string, Outstanding> outstanding_;  // task id -> stream entry
  std::vector<WorkerInfo> workers_;
  Stats stats_;
  size_t window_ = 2;
  std::string runId_;  // of the Redis server the streams were made on
  std::atomic<bool> stopping_{false};
  std::atomic<uint64_t> generation_{0};  // bumped when the streams are recreated
  std::atomic<bool> claimed_{false};      // the result reader reads only while this server holds the claim
  std::string claimValue_;                // owner + pid
  std::chrono::steady_clock::time_point lastClaimNotice_{};
  std::thread results_, monitor_;
};

}  // namespace tessera
