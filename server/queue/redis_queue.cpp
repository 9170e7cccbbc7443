#include "redis_queue.h"
#include "log.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace tessera {

namespace {

constexpr double kConnectTimeout = 2.0;

std::unique_ptr<redis::Connection> connectRetrying(const redis::Address& a, const std::atomic<bool>& stopping) {
  for (int attempt = 0; !stopping; ++attempt) {
    try {
      return std::make_unique<redis::Connection>(a, kConnectTimeout);
    } catch (const redis::Error& e) {
      if (attempt % 10 == 0) logging::warn(std::string(e.what()) + "; retrying");
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
  }
  return nullptr;
}

}  // namespace

RedisQueue::RedisQueue(RedisQueueOptions options)
    : options_(std::move(options)), claimValue_(options_.owner + " pid " + std::to_string(getpid())) {}

bool RedisQueue::claim(redis::Connection& c, bool renewing) {
  constexpr const char* kKey = "tessera:server";
  constexpr const char* kLapseMs = "3000";
  const redis::Reply held = c.command({"GET", kKey});
  const std::string holder = held.type == REDIS_REPLY_STRING ? held.str : "";
  bool ours = holder == claimValue_;
  // Renewing, an empty key means ours lapsed (this process was paused past
  // 3 s) and nobody took it: take it again without resetting anything.
  if (!ours && (!renewing || holder.empty())) {
    // Free, lapsed, or ours from before a restart on the same folder (another pid).
    const bool mineBefore = holder.rfind(options_.owner + " pid ", 0) == 0;
    const redis::Reply set = mineBefore ? c.command({"SET", kKey, claimValue_, "PX", kLapseMs})
                                        : c.command({"SET", kKey, claimValue_, "NX", "PX", kLapseMs});
    ours = set.type == REDIS_REPLY_STATUS;
  }
  if (ours) {
    c.command({"PEXPIRE", kKey, kLapseMs});
    return true;
  }
  const auto now = std::chrono::steady_clock::now();
  if (renewing || now - lastClaimNotice_ > std::chrono::seconds(10)) {
    logging::warn(std::string("another server ") + (renewing ? "has taken over" : "uses") +
                  " this Redis; waiting until its claim lapses (3 s after it stops)", {{"holder", holder}});
    lastClaimNotice_ = now;
  }
  return false;
}

RedisQueue::~RedisQueue() { stop(); }

std::string RedisQueue::runIdOf(redis::Connection& c) {
  const redis::Reply info = c.command({"INFO", "server"});
  const size_t at = info.str.find("run_id:");
  if (at == std::string::npos) return "";
  const size_t end = info.str.find_first_of("\r\n", at);
  return info.str.substr(at + 7, end == std::string::npos ? std::string::npos : end - at - 7);
}

void RedisQueue::resetStreams(redis::Connection& c) {
  runId_ = runIdOf(c);
  // The server's checkpoints are the truth; Redis holds only work in flight.
  c.command({"DEL", redis::kTaskStream, redis::kResultStream});
  // From the start ("0"), not from the end ("$"): a worker still finishing a
  // task of before the reset may add its result between the DEL and the
  // group's creation, and with "$" that entry would never be read, nor deleted.
  // (Read now, it is stored if its pass is still missing: same bits.)
  c.command({"XGROUP", "CREATE", redis::kTaskStream, redis::kTaskGroup, "0", "MKSTREAM"});
  c.command({"XGROUP", "CREATE", redis::kResultStream, redis::kResultGroup, "0", "MKSTREAM"});
  ++generation_;
}

void RedisQueue::start(Listener* listener) {
  listener_ = listener;
  // Returns at once: the monitor connects (and keeps retrying) in the
  // background, so the API answers, and SIGTERM is heard, while Redis is
  // unreachable. Until then there are no free slots and jobs wait queued.
  results_ = std::thread([this] { resultLoop(); });
  monitor_ = std::thread([this] { monitorLoop(); });
}

void RedisQueue::stop() {
  if (stopping_.exchange(true)) return;
  if (results_.joinable()) results_.join();
  if (monitor_.joinable()) monitor_.join();
  // A clean stop hands the Redis over at once rather than after the lapse.
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    if (commands_ && claimed_) {
      const redis::Reply held = commands_->command({"GET", "tessera:server"});
      if (held.type == REDIS_REPLY_STRING && held.str == claimValue_) commands_->command({"DEL", "tessera:server"});
    }
  } catch (const redis::Error&) {
  }
}

size_t RedisQueue::freeSlots() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!commands_) return 0;
  return window_ > outstanding_.size() ? window_ - outstanding_.size() : 0;
}

bool RedisQueue::submit(const proto::RenderTask& task) {
  std::string bytes;
  task.SerializeToString(&bytes);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!commands_) return false;
  try {
    const redis::Reply r = commands_->command({"XADD", redis::kTaskStream, "*", "task", bytes, "job", task.job_id()});
    if (r.type != REDIS_REPLY_STRING) return false;
    outstanding_[task.task_id()] = {r.str, task.job_id()};
    return true;
  } catch (const redis::Error& e) {
    logging::error(e.what());
    commands_.reset();
    return false;
  }
}

void RedisQueue::acknowledge(redis::Connection& c, const std::string& taskEntry) {
  if (taskEntry.empty()) return;
  c.command({"XACK", redis::kTaskStream, redis::kTaskGroup, taskEntry});
  c.command({"XDEL", redis::kTaskStream, taskEntry});
}

void RedisQueue::cancelJob(const std::string& jobId) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!commands_) return;
  try {
    commands_->command({"SET", std::string(redis::kCancelKeyPrefix) + jobId, "1", "EX", "86400"});
    for (auto it = outstanding_.begin(); it != outstanding_.end();) {
      if (it->second.jobId == jobId) {
        acknowledge(*commands_, it->second.entryId);
        it = outstanding_.erase(it);
      } else {
        ++it;
      }
    }
  } catch (const redis::Error& e) {
    logging::error(e.what());
    commands_.reset();
  }
}

void RedisQueue::resultLoop() {
  std::unique_ptr<redis::Connection> c;
  const std::string consumer = "server-" + std::to_string(getpid());
  uint64_t generation = 0;
  while (!stopping_) {
    if (!claimed_) {  // another server's results, or streams not made yet
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    try {
      if (!c || generation != generation_) {
        c = connectRetrying(options_.address, stopping_);
        if (!c) return;
        generation = generation_;
      }
      const redis::Reply r = c->command({"XREADGROUP", "GROUP", redis::kResultGroup, consumer, "COUNT", "64", "BLOCK",
                                         "500", "STREAMS", redis::kResultStream, ">"});
      if (r.isError()) {
        // The group vanished (Redis restarted empty): the monitor recreates the streams.
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        std::lock_guard<std::mutex> lock(mutex_);
        // Unless the monitor has just done so: recreating them deletes the
        // stream this read was blocked on, and Redis answers it with an error
        // too. Taking that for a loss reset the streams again, for ever.
        if (generation != generation_) continue;  // the loop's top reconnects
        if (commands_) {
          logging::error("Redis lost the streams (" + r.str + ")");
          commands_.reset();
        }
        continue;
      }
      if (r.isNil() || r.elements.empty()) continue;
      // Handle the whole batch, then acknowledge it in four commands (not four per entry).
      std::vector<std::string> taskEntries = {"XACK", redis::kTaskStream, redis::kTaskGroup};
      std::vector<std::string> resultEntries = {"XACK", redis::kResultStream, redis::kResultGroup};
      for (const redis::Reply& entry : r.elements[0].elements[1].elements) {
        proto::WorkerToServer m;
        const std::string taskEntry = redis::streamField(entry, "entry");
        if (m.ParseFromString(redis::streamField(entry, "msg"))) {
          const std::string taskId = m.has_result() ? m.result().task_id() : m.has_failure() ? m.failure().task_id() : "";
          {
            std::lock_guard<std::mutex> lock(mutex_);
            outstanding_.erase(taskId);
          }
          if (m.has_result()) listener_->onResult(m.result());
          if (m.has_failure()) listener_->onFailure(m.failure());
        }
        // Stored (or dropped as a duplicate): now the task may leave Redis.
        if (!taskEntry.empty()) taskEntries.push_back(taskEntry);
        resultEntries.push_back(entry.elements[0].str);
      }
      if (taskEntries.size() > 3) {
        c->command(taskEntries);
        taskEntries[0] = "XDEL";
        taskEntries.erase(taskEntries.begin() + 2);  // XDEL key id...
        c->command(taskEntries);
      }
      c->command(resultEntries);
      resultEntries[0] = "XDEL";
      resultEntries.erase(resultEntries.begin() + 2);
      c->command(resultEntries);
      listener_->onCapacity();
    } catch (const redis::Error& e) {
      logging::warn(std::string("results: ") + e.what());
      c.reset();
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
}

void RedisQueue::monitorLoop() {
  std::unique_ptr<redis::Connection> c;
  for (bool first = true; !stopping_; first = false) {
    if (!first) std::this_thread::sleep_for(std::chrono::milliseconds(500));
    std::vector<std::string> lost;
    bool reset = false;
    bool healthy;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      healthy = commands_ != nullptr;
      if (commands_) {
        // A quiet connection can be dead, or Redis restarted (even with AOF it may
        // have lost the last entries): a new run id resets the streams.
        try {
          if (runIdOf(*commands_) != runId_ || !claim(*commands_, true)) healthy = false;
        } catch (const redis::Error&) {
          healthy = false;
        }
        if (!healthy) {
          logging::warn("Redis connection reset");
          commands_.reset();
        }
      }
    }
    if (!healthy) {
      // Reconnect without the lock: the API keeps answering (with no free slots) meanwhile.
      claimed_ = false;
      std::unique_ptr<redis::Connection> fresh = connectRetrying(options_.address, stopping_);
      if (!fresh) continue;
      try {
        if (!claim(*fresh, false)) continue;  // another server's Redis for now: its streams stay as they are
        resetStreams(*fresh);
      } catch (const redis::Error& e) {
        continue;
      }
      claimed_ = true;
      std::lock_guard<std::mutex> lock(mutex_);
      commands_ = std::move(fresh);
      for (const auto& [taskId, o] : outstanding_) lost.push_back(taskId);
      outstanding_.clear();
      reset = true;
      // Whatever noticed the failure (this loop, a submit, the result reader), it ends here.
      if (first)
        logging::info("connected to Redis");
      else
        logging::info("reconnected to Redis; resending work in flight (" + std::to_string(lost.size()) + " tasks)");
    }
    for (const std::string& id : lost) listener_->onTaskLost(id, false, "Redis connection was reset");
    if (reset) listener_->onCapacity();
    try {
      if (!c) c = connectRetrying(options_.address, stopping_);
      if (!c) return;
      // Workers and their heartbeats.
      std::vector<WorkerInfo> found;
      uint64_t reclaimed = 0;
      std::string cursor = "0";
      do {
        const redis::Reply r = c->command({"SCAN", cursor, "MATCH", std::string(redis::kWorkerKeyPrefix) + "*", "COUNT", "100"});
        if (r.elements.size() < 2) break;
        cursor = r.elements[0].str;
        for (const redis::Reply& key : r.elements[1].elements) {
          const redis::Reply value = c->command({"GET", key.str});
          proto::Heartbeat hb;
          if (value.type != REDIS_REPLY_STRING || !hb.ParseFromString(value.str)) continue;
          WorkerInfo w;
          w.id = hb.worker_id();
          w.threads = hb.threads();
          w.alive = true;
          w.busyTask = hb.busy_task_id();
          w.tasksDone = hb.tasks_done();
          w.host = hb.host();
          w.pid = hb.pid();
          w.restarts = 0;
          reclaimed += hb.tasks_reclaimed();
          found.push_back(w);
        }
      } while (cursor != "0");
      const redis::Reply len = c->command({"XLEN", redis::kTaskStream});
      const redis::Reply pending = c->command({"XPENDING", redis::kTaskStream, redis::kTaskGroup});
      std::map<std::string, uint64_t> perWorker;
      if (pending.elements.size() >= 4)
        for (const redis::Reply& p : pending.elements[3].elements)
          if (p.elements.size() >= 2) perWorker[p.elements[0].str] = std::stoull(p.elements[1].str);
      for (WorkerInfo& w : found) w.tasksHeld = perWorker.count(w.id) ? perWorker[w.id] : 0;
      size_t threads = 0;
      for (const WorkerInfo& w : found) threads += w.threads;
      bool grew = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const size_t window = std::max<size_t>(2, size_t(options_.tasksPerThread) * threads);
        grew = window > window_;
        window_ = window;
        workers_ = found;
        stats_.reclaimed = reclaimed;
        stats_.streamLength = size_t(len.integer);
        stats_.pendingPerWorker = perWorker;
      }
      if (grew) listener_->onCapacity();
    } catch (const redis::Error& e) {
      c.reset();
    }
  }
}

std::vector<WorkerInfo> RedisQueue::workers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return workers_;
}

std::string RedisQueue::url() const {
  const redis::Address& a = options_.address;
  return "redis://" + a.host + ":" + std::to_string(a.port) + (a.db ? "/" + std::to_string(a.db) : "");
}

std::string RedisQueue::metricsText() const {
  const Stats s = stats();
  std::string o;
  o += "# HELP tessera_redis_task_stream_length Entries in the Redis task stream.\n# TYPE tessera_redis_task_stream_length gauge\n";
  o += "tessera_redis_task_stream_length " + std::to_string(s.streamLength) + "\n";
  o += "# HELP tessera_tasks_reclaimed_total Tasks workers took over after a lease expired.\n# TYPE tessera_tasks_reclaimed_total counter\n";
  o += "tessera_tasks_reclaimed_total " + std::to_string(s.reclaimed) + "\n";
  o += "# HELP tessera_worker_pending_tasks Tasks delivered to a worker and not yet acknowledged.\n# TYPE tessera_worker_pending_tasks gauge\n";
  for (const auto& [worker, n] : s.pendingPerWorker)
    o += "tessera_worker_pending_tasks{worker=\"" + worker + "\"} " + std::to_string(n) + "\n";
  return o;
}

RedisQueue::Stats RedisQueue::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace tessera
