#pragma once
// The transport between the scheduler and the workers. The scheduler decides
// what runs next; a WorkQueue only carries tasks out and results back, keeps
// track of which worker holds which task, and reports tasks that are lost
// (dead or silent workers). Backends: EmbeddedQueue (local worker processes
// on pipes) now, Redis Streams (farm mode) as a second implementation.
#include <cstdint>
#include <string>
#include <vector>

#include "tessera.pb.h"

namespace tessera {

struct WorkerInfo {
  std::string id, host;
  uint32_t pid = 0, threads = 0;
  bool alive = false;
  double secondsSinceHeartbeat = 0;
  std::string busyTask;
  uint64_t tasksDone = 0;
  size_t tasksHeld = 0;
  uint32_t restarts = 0;
};

class WorkQueue {
 public:
  // Called from the backend's own threads, never with a backend lock held.
  class Listener {
   public:
    virtual ~Listener() = default;
    virtual void onResult(const proto::TaskResult& result) = 0;
    virtual void onFailure(const proto::TaskFailure& failure) = 0;
    // The task will not come back: its worker died or fell silent. `wasRunning`:
    // the worker was rendering it (as opposed to holding it in its queue).
    virtual void onTaskLost(const std::string& taskId, bool wasRunning, const std::string& why) = 0;
    // Room for more tasks (a worker joined or finished one).
    virtual void onCapacity() = 0;
  };

  virtual ~WorkQueue() = default;
  virtual void start(Listener* listener) = 0;
  virtual void stop() = 0;
  // How many more tasks the backend wants now (a bounded window per worker).
  virtual size_t freeSlots() const = 0;
  // false: no worker could take it now (the scheduler keeps it for later).
  virtual bool submit(const proto::RenderTask& task) = 0;
  // Tells workers to drop the job's tasks; they are not reported lost.
  virtual void cancelJob(const std::string& jobId) = 0;
  virtual std::vector<WorkerInfo> workers() const = 0;
  virtual std::string name() const = 0;
  // Where workers on other hosts join this queue; empty if they cannot.
  virtual std::string url() const { return ""; }
  // Backend-specific lines for GET /metrics (Prometheus text), if any.
  virtual std::string metricsText() const { return ""; }
};

}  // namespace tessera
