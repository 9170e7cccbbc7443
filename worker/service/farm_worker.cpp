#include "farm_worker.h"
#include "log.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include "asset_cache.h"
#include "redis_wire.h"
#include "task_runner.h"

namespace tessera {

namespace {

std::atomic<bool> gStop{false};
void onTerm(int) { gStop = true; }

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// How many tasks wait in memory behind the one rendering. One is enough for
// the next task to be at hand the moment a render ends: on a loaded machine
// each Redis round trip waits for redis-server to be scheduled, and a worker
// that fetched only after finishing sat idle for those waits.
constexpr size_t kPrefetch = 1;
constexpr milliseconds kCancelPoll{200};
constexpr milliseconds kAutoclaimEvery{500};
// After SIGTERM, how long the keeper keeps trying to post what is left
// (Redis may be gone): whatever it could not post is taken over after a lease.
constexpr milliseconds kShutdownDrain{5000};
// Renders of a task after its first holder lost it; this many and it fails.
constexpr long long kMaxRestarts = 3;

struct HeldTask {
  std::string entryId;
  proto::RenderTask task;
  bool reclaimed = false;  // taken over from a worker that went silent
};

// What the keeper sends, in order: a result or failure (and the entry it
// answers), or an acknowledgement of an entry that will not be rendered.
struct Outgoing {
  std::string entryId;
  std::string message;  // serialized WorkerToServer; empty: acknowledge and delete the entry
};

// Three threads besides the heartbeat, each with its own Redis connection:
//   render (run())   takes the next held task, renders it, hands the result on;
//   fetcher          keeps kPrefetch tasks in hand (XAUTOCLAIM after a lease,
//                    else XREADGROUP), so the render thread never waits on Redis;
//   keeper           posts results, renews the claim on every task held
//                    (rendering or waiting) every lease/4, and watches their
//                    jobs' cancel keys every 200 ms.
// A worker that stops (SIGSTOP, kill -9, a cut link) stops renewing: every
// task it held, rendering or waiting, is taken over once its lease runs out.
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
    cache_.checkAccess();
    logging::info("farm worker on " + options_.redisUrl + ", server " + options_.serverUrl + ", " +
                      std::to_string(runner_.threads()) + " threads",
                  {{"worker", id_}});
    std::thread heartbeat([this] { heartbeatLoop(); });
    std::thread fetcher([this] { fetchLoop(); });
    std::thread keeper([this] { keepLoop(); });
    renderLoop();  // returns after SIGTERM, once the fetcher has stopped and nothing is left in hand
    fetcher.join();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      rendering_ = false;  // the keeper posts what is left, then ends
    }
    changed_.notify_all();
    keeper.join();
    heartbeat.join();
    return 0;
  }

 private:
  long long leaseMs() const { return std::max(1LL, (long long)(options_.leaseSeconds * 1000)); }

  // -- render thread ---------------------------------------------------------
  void renderLoop() {
    for (;;) {
      HeldTask held;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        // On SIGTERM the tasks already in hand are still rendered, those the
        // fetcher is still taking too: nobody else could have them before
        // their lease ran out.
        changed_.wait_for(lock, kCancelPoll, [this] { return !ready_.empty() || fetcherDone_; });
        if (ready_.empty()) {
          if (fetcherDone_) return;
          continue;
        }
        held = std::move(ready_.front());
        ready_.pop_front();
        if (canceledJobs_.count(held.task.job_id())) {
          outbox_.push_back({held.entryId, ""});
          changed_.notify_all();
          continue;
        }
        current_ = &held;
        cancelCurrent_ = false;
      }
      changed_.notify_all();  // room for the fetcher to fetch the next one
      if (held.reclaimed && failIfItKeepsKillingWorkers(held)) continue;
      proto::WorkerToServer out;
      bool rendered = false;
      try {
        rendered = runner_.run(held.task, cancelCurrent_, *out.mutable_result());
        if (rendered) out.mutable_result()->set_worker_id(id_);
      } catch (const std::exception& e) {
        out = failure(held.task, e.what());
        rendered = true;
      }
      Outgoing o{held.entryId, ""};
      if (rendered) out.SerializeToString(&o.message);  // else canceled while rendering: just acknowledge
      finishCurrent(std::move(o));
    }
  }

  proto::WorkerToServer failure(const proto::RenderTask& task, const std::string& message) const {
    proto::WorkerToServer m;
    auto* f = m.mutable_failure();
    f->set_task_id(task.task_id());
    f->set_job_id(task.job_id());
    f->set_worker_id(id_);
    f->set_message(message);
    return m;
  }

  // The render thread is done with current_: its answer goes to the keeper.
  void finishCurrent(Outgoing answer) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      outbox_.push_back(std::move(answer));
      current_ = nullptr;
      ++tasksDone_;
    }
    changed_.notify_all();
  }

  // A task that kills or stalls every worker that renders it would go round
  // the farm for ever: each render of a taken-over task is counted in Redis
  // (before it starts, so a crash cannot lose the count) and the
  // kMaxRestarts-th fails it. Counting renders rather than deliveries keeps a
  // task that only waited behind a dying render from being blamed for it.
  bool failIfItKeepsKillingWorkers(const HeldTask& held) {
    long long restarts = 0;
    try {
      if (!restarts_) restarts_ = std::make_unique<redis::Connection>(address_, 2.0);
      const std::string key = "tessera:restarts:" + held.entryId;
      restarts = restarts_->command({"INCR", key}).integer;
      restarts_->command({"EXPIRE", key, "86400"});
    } catch (const redis::Error&) {
      restarts_.reset();  // render it anyway: a lost count only delays the verdict
    }
    if (restarts < kMaxRestarts) return false;
    Outgoing o{held.entryId, ""};
    failure(held.task, "tile " + std::to_string(held.task.tile_index()) + " of pass " +
                           std::to_string(held.task.pass_index()) + " was lost by " + std::to_string(restarts) +
                           " workers that rendered it (killed or stalled); the scene may crash the renderer")
        .SerializeToString(&o.message);
    finishCurrent(std::move(o));
    return true;
  }

  // -- fetcher ---------------------------------------------------------------
  void fetchLoop() {
    std::unique_ptr<redis::Connection> c;
    Clock::time_point lastAutoclaim{};
    while (!gStop) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait_for(lock, kCancelPoll, [this] { return ready_.size() < kPrefetch || gStop; });
        if (ready_.size() >= kPrefetch || gStop) continue;
      }
      try {
        if (!c) {
          c = std::make_unique<redis::Connection>(address_, 2.0);
          c->command({"XGROUP", "CREATE", redis::kTaskStream, redis::kTaskGroup, "$", "MKSTREAM"});  // BUSYGROUP is fine
        }
        // Take over a task whose holder has been silent for a whole lease.
        if (Clock::now() - lastAutoclaim > kAutoclaimEvery) {
          lastAutoclaim = Clock::now();
          const redis::Reply r = c->command({"XAUTOCLAIM", redis::kTaskStream, redis::kTaskGroup, id_,
                                             std::to_string(leaseMs()), "0-0", "COUNT", "1"});
          if (!r.isError() && r.elements.size() >= 2 && !r.elements[1].elements.empty() &&
              r.elements[1].elements[0].elements.size() >= 2) {
            ++reclaimed_;
            accept(*c, r.elements[1].elements[0], true);
            continue;
          }
        }
        const redis::Reply r = c->command({"XREADGROUP", "GROUP", redis::kTaskGroup, id_, "COUNT", "1", "BLOCK",
                                           "500", "STREAMS", redis::kTaskStream, ">"});
        if (r.isError()) {  // no group yet: the server (re)creates the streams
          std::this_thread::sleep_for(milliseconds(200));
          continue;
        }
        if (r.isNil() || r.elements.empty()) continue;
        for (const redis::Reply& entry : r.elements[0].elements[1].elements) accept(*c, entry, false);
      } catch (const redis::Error& e) {
        logging::warn(std::string(e.what()) + "; retrying", {{"worker", id_}});
        c.reset();
        std::this_thread::sleep_for(milliseconds(500));
      }
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fetcherDone_ = true;
    }
    changed_.notify_all();
  }

  // A fetched entry: held for rendering, or only acknowledged (unreadable,
  // or its job was canceled).
  void accept(redis::Connection& c, const redis::Reply& entry, bool reclaimed) {
    const std::string entryId = entry.elements[0].str;
    HeldTask held{entryId, {}, reclaimed};
    bool render = held.task.ParseFromString(redis::streamField(entry, "task"));
    const bool canceled = render && isCanceled(c, held.task.job_id());
    {
      std::lock_guard<std::mutex> lock(mutex_);
      // Our own task back from XAUTOCLAIM (the keeper was slower than a lease): it is in hand already.
      if ((current_ && entryId == current_->entryId) ||
          std::any_of(ready_.begin(), ready_.end(), [&](const HeldTask& h) { return h.entryId == entryId; }) ||
          std::any_of(outbox_.begin(), outbox_.end(), [&](const Outgoing& o) { return o.entryId == entryId; }))
        return;
      if (render && !canceled) ready_.push_back(std::move(held));
      else if (!canceled) outbox_.push_back({entryId, ""});
    }
    if (canceled) dropCanceled({held.task.job_id()}, entryId);
    changed_.notify_all();
  }

  static bool isCanceled(redis::Connection& c, const std::string& jobId) {
    return c.command({"EXISTS", std::string(redis::kCancelKeyPrefix) + jobId}).integer > 0;
  }

  // -- keeper ----------------------------------------------------------------
  void keepLoop() {
    std::unique_ptr<redis::Connection> c;
    const milliseconds renewEvery(std::max(100LL, leaseMs() / 4));
    auto nextRenew = Clock::now() + renewEvery, nextCancelPoll = Clock::now() + kCancelPoll;
    std::optional<Clock::time_point> giveUpAt;  // set once rendering is over
    for (;;) {
      std::optional<Outgoing> sending;
      std::vector<std::string> held, jobs;
      bool renew = false, poll = false;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait_until(lock, std::min(nextRenew, nextCancelPoll), [this] { return !outbox_.empty() || !rendering_; });
        if (!rendering_) {
          if (outbox_.empty()) return;
          if (!giveUpAt) giveUpAt = Clock::now() + kShutdownDrain;
          if (Clock::now() > *giveUpAt) {
            logging::warn(std::to_string(outbox_.size()) +
                              " result(s) not posted; their tasks go to another worker after the lease",
                          {{"worker", id_}});
            return;
          }
        }
        if (!outbox_.empty()) sending = outbox_.front();  // removed once sent: a broken connection sends it again
        const auto now = Clock::now();
        renew = now >= nextRenew;
        poll = now >= nextCancelPoll;
        if (renew || poll) {
          if (current_) {
            held.push_back(current_->entryId);
            jobs.push_back(current_->task.job_id());
          }
          for (const HeldTask& h : ready_) {
            held.push_back(h.entryId);
            jobs.push_back(h.task.job_id());
          }
        }
      }
      try {
        if (!c) c = std::make_unique<redis::Connection>(address_, 2.0);
        if (sending) {
          if (!sending->message.empty()) {
            // A result goes back to the server, which acknowledges the task once it is stored.
            const redis::Reply r =
                c->command({"XADD", redis::kResultStream, "*", "msg", sending->message, "entry", sending->entryId});
            if (r.isError()) throw redis::Error("cannot post a result: " + r.str);
          } else {
            c->command({"XACK", redis::kTaskStream, redis::kTaskGroup, sending->entryId});
            c->command({"XDEL", redis::kTaskStream, sending->entryId});
          }
          std::lock_guard<std::mutex> lock(mutex_);
          outbox_.pop_front();
        }
        if (renew) {
          nextRenew = Clock::now() + renewEvery;
          if (!held.empty()) {
            std::vector<std::string> cmd = {"XCLAIM", redis::kTaskStream, redis::kTaskGroup, id_, "0"};
            cmd.insert(cmd.end(), held.begin(), held.end());
            cmd.push_back("JUSTID");
            c->command(cmd);
          }
        }
        if (poll) {
          nextCancelPoll = Clock::now() + kCancelPoll;
          std::set<std::string> canceled;
          for (const std::string& job : std::set<std::string>(jobs.begin(), jobs.end()))
            if (isCanceled(*c, job)) canceled.insert(job);
          if (!canceled.empty()) dropCanceled(canceled);
        }
      } catch (const redis::Error& e) {
        logging::warn(std::string(e.what()) + "; retrying", {{"worker", id_}});
        c.reset();
        std::this_thread::sleep_for(milliseconds(500));
      }
    }
  }

  // Stops the render of a canceled job and lets go of its waiting tasks (and
  // of `alsoAcknowledge`, one just fetched).
  void dropCanceled(const std::set<std::string>& jobs, const std::string& alsoAcknowledge = "") {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      canceledJobs_.insert(jobs.begin(), jobs.end());
      if (!alsoAcknowledge.empty()) outbox_.push_back({alsoAcknowledge, ""});
      if (current_ && jobs.count(current_->task.job_id())) cancelCurrent_ = true;
      for (auto it = ready_.begin(); it != ready_.end();) {
        if (jobs.count(it->task.job_id())) {
          outbox_.push_back({it->entryId, ""});
          it = ready_.erase(it);
        } else {
          ++it;
        }
      }
    }
    changed_.notify_all();
  }

  // -- heartbeat -------------------------------------------------------------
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
          if (current_) hb.set_busy_task_id(current_->task.task_id());
          hb.set_tasks_done(tasksDone_);
        }
        std::string bytes;
        hb.SerializeToString(&bytes);
        c->command({"SET", key, bytes, "EX", ttl});
      } catch (const redis::Error&) {
        c.reset();
      }
      for (int i = 0; i < 10 && !gStop; ++i) std::this_thread::sleep_for(milliseconds(100));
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

  std::mutex mutex_;
  std::condition_variable changed_;  // any of the below changed
  std::deque<HeldTask> ready_;       // fetched, waiting for the render thread
  const HeldTask* current_ = nullptr;  // the render thread's, while it renders
  std::atomic<bool> cancelCurrent_{false};
  std::deque<Outgoing> outbox_;
  std::set<std::string> canceledJobs_;
  bool rendering_ = true, fetcherDone_ = false;
  std::unique_ptr<redis::Connection> restarts_;  // the render thread's, for counting restarts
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
