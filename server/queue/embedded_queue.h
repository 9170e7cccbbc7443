#pragma once
// The embedded backend: `--workers N` local tessera-worker processes, each
// spawned with `--pipe` and fed length-prefixed proto frames on its stdin.
// A worker that dies is restarted; its tasks are reported lost. A worker
// whose heartbeats stop for longer than the lease is killed and restarted.
#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "work_queue.h"

namespace tessera {

struct EmbeddedQueueOptions {
  std::string workerBinary;  // path to tessera-worker
  std::string dataDir;
  int workers = 1;
  int threadsPerWorker = 0;  // 0: all cores / workers
  double leaseSeconds = 30;
  int tasksPerWorker = 2;    // one rendering, one waiting: no idle gap between tasks
};

class EmbeddedQueue : public WorkQueue {
 public:
  explicit EmbeddedQueue(EmbeddedQueueOptions options);
  ~EmbeddedQueue() override;

  void start(Listener* listener) override;
  void stop() override;
  size_t freeSlots() const override;
  bool submit(const proto::RenderTask& task) override;
  void cancelJob(const std::string& jobId) override;
  std::vector<WorkerInfo> workers() const override;
  std::string name() const override { return "embedded"; }

  // For tests: the worker processes' pids.
  std::vector<pid_t> workerPids() const;

 private:
  using Clock = std::chrono::steady_clock;
  struct HeldTask {
    proto::RenderTask task;
  };
  struct Worker {
    int slot = 0;
    pid_t pid = -1;
    int toWorker = -1, fromWorker = -1;
    bool alive = false;
    std::string id;
    uint32_t threads = 0;
    Clock::time_point lastHeard;
    std::string busyTask;
    uint64_t tasksDone = 0;
    uint32_t restarts = 0;
    std::vector<HeldTask> held;  // in dispatch order: the first is the one rendering
    std::thread reader;
  };

  void spawn(Worker& w);
  void readLoop(Worker* w, pid_t pid);
  void workerGone(Worker* w, pid_t pid, const std::string& why);
  void monitorLoop();

  EmbeddedQueueOptions options_;
  Listener* listener_ = nullptr;
  mutable std::mutex mutex_;
  std::condition_variable stopCv_;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::thread monitor_;
  std::atomic<bool> stopping_{false};
};

}  // namespace tessera
