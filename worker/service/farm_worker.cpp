#include "farm_worker.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>

#include "asset_cache.h"
#include "redis_wire.h"
#include "task_runner.h"

namespace tessera {

namespace {

std::atomic<bool> gStop{false};
void onTerm(int) { gStop = true; }

using Clock = std::chrono::steady_clock;

class FarmWorker {
 public:
  explicit FarmWorker(const FarmWorkerOptions& o)
      : options_(o),
        address_(redis::parseUrl(o.redisUrl)),
        cache_(AssetCacheOptions{o.serverUrl, o.token, o.cacheDir, o.cacheBytes}),
        runner_([this](const proto::AssetRef& ref) { return cache_.pathFor(ref); }, o.threads) {
    char host[256] = {0};
    ::gethostname(host, sizeof host - 1);
    host_ = host;
    id_ = o.workerId.empty() ? host_ + "-" + std::to_string(getpid()) : o.workerId;
  }

  int run() {
    std::fprintf(stderr, "tessera-worker %s: farm worker on %s, server %s, %d threads\n", id_.c_str(),
                 options_.redisUrl.c_str(), options_.serverUrl.c_str(), runner_.threads());
    std::thread heartbeat([this] { heartbeatLoop(); });
    while (!gStop) {
      try {
        if (!redis_) {
          redis_ = std::make_unique<redis::Connection>(address_, 2.0);
          redis_->command({"XGROUP", "CREATE", redis::kTaskStream, redis::kTaskGroup, "$", "MKSTREAM"});  // BUSYGROUP is fine
        }
        step();
      } catch (const redis::Error& e) {
        std::fprintf(stderr, "tessera-worker %s: %s; retrying\n", id_.c_str(), e.what());
        redis_.reset();
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
      }
    }
    heartbeat.join();
    return 0;
  }

 private:
  long long leaseMs() const { return std::max(1LL, (long long)(options_.leaseSeconds * 1000)); }

  void step() {
    // Take over a task whose holder has been silent for a whole lease.
    if (Clock::now() - lastAutoclaim_ > std::chrono::milliseconds(500)) {
      lastAutoclaim_ = Clock::now();
      const redis::Reply r = redis_->command({"XAUTOCLAIM", redis::kTaskStream, redis::kTaskGroup, id_,
                                              std::to_string(leaseMs()), "0-0", "COUNT", "1"});
      if (!r.isError() && r.elements.size() >= 2)
        for (const redis::Reply& entry : r.elements[1].elements)
          if (entry.elements.size() >= 2) {
            ++reclaimed_;
            process(entry, true);
            return;
          }
    }
    const redis::Reply r = redis_->command({"XREADGROUP", "GROUP", redis::kTaskGroup, id_, "COUNT", "1", "BLOCK", "500",
                                            "STREAMS", redis::kTaskStream, ">"});
    if (r.isError()) {  // no group yet: the server (re)creates the streams
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      return;
    }
    if (r.isNil() || r.elements.empty()) return;
    for (const redis::Reply& entry : r.elements[0].elements[1].elements) process(entry, false);
  }

  bool canceled(redis::Connection& c, const std::string& jobId) {
    const redis::Reply r = c.command({"EXISTS", std::string(redis::kCancelKeyPrefix) + jobId});
    return r.integer > 0;
  }

  void send(const proto::WorkerToServer& m, const std::string& entryId) {
    std::string bytes;
    m.SerializeToString(&bytes);
    redis_->command({"XADD", redis::kResultStream, "*", "msg", bytes, "entry", entryId});
  }

  void process(const redis::Reply& entry, bool claimed) {
    const std::string entryId = entry.elements[0].str;
    proto::RenderTask task;
    if (!task.ParseFromString(redis::streamField(entry, "task"))) {
      redis_->command({"XACK", redis::kTaskStream, redis::kTaskGroup, entryId});
      return;
    }
    if (canceled(*redis_, task.job_id())) {
      redis_->command({"XACK", redis::kTaskStream, redis::kTaskGroup, entryId});
      redis_->command({"XDEL", redis::kTaskStream, entryId});
      return;
    }
    if (claimed) {
      // Every delivery but the first was a worker that died or stalled on it.
      const redis::Reply p = redis_->command({"XPENDING", redis::kTaskStream, redis::kTaskGroup, entryId, entryId, "1"});
      const long long deliveries = p.elements.empty() || p.elements[0].elements.size() < 4 ? 1 : p.elements[0].elements[3].integer;
      if (deliveries > 3) {
        proto::WorkerToServer f;
        auto* failure = f.mutable_failure();
        failure->set_task_id(task.task_id());
        failure->set_job_id(task.job_id());
        failure->set_worker_id(id_);
        failure->set_message("tile " + std::to_string(task.tile_index()) + " of pass " + std::to_string(task.pass_index()) +
                             " stalled or killed " + std::to_string(deliveries - 1) + " workers; the scene may crash the renderer");
        send(f, entryId);
        return;
      }
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      busyTask_ = task.task_id();
    }
    std::atomic<bool> cancel{false};
    bool done = false;
    std::mutex doneMutex;
    std::condition_variable doneCv;
    // Renew the claim while rendering (every lease/4), so the task is not taken
    // over, and watch for a cancel (every 200 ms, whatever the lease). Woken
    // as soon as the task ends, so a short task does not wait on it.
    std::thread renew([&] {
      std::unique_ptr<redis::Connection> c;
      const std::chrono::milliseconds renewEvery(std::max(100LL, leaseMs() / 4));
      const auto wake = std::min(renewEvery, std::chrono::milliseconds(200));
      auto nextRenew = Clock::now();
      std::unique_lock<std::mutex> lock(doneMutex);
      while (!doneCv.wait_for(lock, wake, [&] { return done; })) {
        lock.unlock();
        try {
          if (!c) c = std::make_unique<redis::Connection>(address_, 2.0);
          if (Clock::now() >= nextRenew) {
            nextRenew = Clock::now() + renewEvery;
            c->command({"XCLAIM", redis::kTaskStream, redis::kTaskGroup, id_, "0", entryId, "JUSTID"});
          }
          if (canceled(*c, task.job_id())) cancel = true;
        } catch (const redis::Error&) {
          c.reset();
        }
        lock.lock();
      }
    });
    proto::WorkerToServer out;
    bool rendered = false;
    try {
      rendered = runner_.run(task, cancel, *out.mutable_result());
      if (rendered) out.mutable_result()->set_worker_id(id_);
    } catch (const std::exception& e) {
      auto* failure = out.mutable_failure();
      failure->set_task_id(task.task_id());
      failure->set_job_id(task.job_id());
      failure->set_worker_id(id_);
      failure->set_message(e.what());
      rendered = true;
    }
    {
      std::lock_guard<std::mutex> lock(doneMutex);
      done = true;
    }
    doneCv.notify_all();
    renew.join();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      busyTask_.clear();
      ++tasksDone_;
    }
    if (rendered) send(out, entryId);
    else {  // canceled while rendering
      redis_->command({"XACK", redis::kTaskStream, redis::kTaskGroup, entryId});
      redis_->command({"XDEL", redis::kTaskStream, entryId});
    }
  }

  void heartbeatLoop() {
    std::unique_ptr<redis::Connection> c;
    const std::string key = std::string(redis::kWorkerKeyPrefix) + id_;
    const std::string ttl = std::to_string(std::max(3, int(options_.leaseSeconds)));
    while (!gStop) {
      try {
        if (!c) c = std::make_unique<redis::Connection>(address_, 2.0);
        proto::Heartbeat hb;
        hb.set_worker_id(id_);
        hb.set_threads(uint32_t(runner_.threads()));
        hb.set_host(host_);
        hb.set_pid(uint32_t(getpid()));
        hb.set_tasks_reclaimed(reclaimed_);
        {
          std::lock_guard<std::mutex> lock(mutex_);
          hb.set_busy_task_id(busyTask_);
          hb.set_tasks_done(tasksDone_);
        }
        std::string bytes;
        hb.SerializeToString(&bytes);
        c->command({"SET", key, bytes, "EX", ttl});
      } catch (const redis::Error&) {
        c.reset();
      }
      for (int i = 0; i < 10 && !gStop; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    try {
      if (c) c->command({"DEL", key});
    } catch (const redis::Error&) {
    }
  }

  FarmWorkerOptions options_;
  redis::Address address_;
  AssetCache cache_;
  TaskRunner runner_;
  std::string host_, id_;
  std::unique_ptr<redis::Connection> redis_;
  Clock::time_point lastAutoclaim_{};
  std::mutex mutex_;
  std::string busyTask_;
  uint64_t tasksDone_ = 0;
  std::atomic<uint64_t> reclaimed_{0};
};

}  // namespace

int runFarmWorker(const FarmWorkerOptions& options) {
  ::signal(SIGTERM, onTerm);
  ::signal(SIGINT, onTerm);
  return FarmWorker(options).run();
}

}  // namespace tessera
