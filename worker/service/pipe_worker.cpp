#include "pipe_worker.h"
#include "log.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <set>
#include <thread>

#include "framing.h"
#include "render/errors.h"
#include "render_task.h"
#include "task_runner.h"

namespace tessera {

namespace {

class PipeWorker {
 public:
  explicit PipeWorker(const PipeWorkerOptions& o)
      : options_(o), runner_([this](const proto::AssetRef& ref) { return assetPath(options_.dataDir, ref); }, o.threads) {}

  int run() {
    hello();
    std::thread reader([this] { readLoop(); });
    std::thread heartbeat([this] { heartbeatLoop(); });
    workLoop();
    reader.join();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    heartbeat.join();
    return 0;
  }

 private:
  void send(const proto::WorkerToServer& message) {
    std::lock_guard<std::mutex> lock(writeMutex_);
    if (!writeFrame(STDOUT_FILENO, message)) {
      logging::info("the server closed the pipe", {{"worker", options_.workerId}});
      _exit(0);
    }
  }

  void hello() {
    proto::WorkerToServer m;
    auto* h = m.mutable_hello();
    h->set_worker_id(options_.workerId);
    h->set_threads(uint32_t(runner_.threads()));
    h->set_pid(uint32_t(getpid()));
    send(m);
  }

  void readLoop() {
    for (;;) {
      proto::ServerToWorker m;
      std::string error;
      if (!readFrame(STDIN_FILENO, m, &error)) {
        if (!error.empty()) logging::error(error, {{"worker", options_.workerId}});
        break;
      }
      std::lock_guard<std::mutex> lock(mutex_);
      if (m.has_task()) {
        queue_.push_back(m.task());
      } else if (m.has_cancel()) {
        canceledJobs_.insert(m.cancel().job_id());
        if (busyJob_ == m.cancel().job_id()) cancelBusy_ = true;
        for (auto it = queue_.begin(); it != queue_.end();)
          it = it->job_id() == m.cancel().job_id() ? queue_.erase(it) : it + 1;
      }
      wake_.notify_all();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    inputClosed_ = true;
    cancelBusy_ = true;
    wake_.notify_all();
  }

  void heartbeatLoop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stopping_) {
      wake_.wait_for(lock, std::chrono::seconds(1));
      if (stopping_) break;
      proto::WorkerToServer m;
      auto* h = m.mutable_heartbeat();
      h->set_worker_id(options_.workerId);
      h->set_threads(uint32_t(runner_.threads()));
      h->set_busy_task_id(busyTask_);
      h->set_tasks_done(tasksDone_);
      lock.unlock();
      send(m);
      lock.lock();
    }
  }

  void workLoop() {
    for (;;) {
      proto::RenderTask task;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return !queue_.empty() || inputClosed_; });
        if (queue_.empty()) return;
        task = queue_.front();
        queue_.pop_front();
        if (canceledJobs_.count(task.job_id())) continue;
        busyTask_ = task.task_id();
        busyJob_ = task.job_id();
        cancelBusy_ = false;
      }
      proto::WorkerToServer out;
      try {
        proto::TaskResult* result = out.mutable_result();
        if (runner_.run(task, cancelBusy_, *result)) {
          result->set_worker_id(options_.workerId);
          send(out);
        }
      } catch (const std::exception& e) {
        proto::WorkerToServer f;
        auto* failure = f.mutable_failure();
        failure->set_task_id(task.task_id());
        failure->set_job_id(task.job_id());
        failure->set_worker_id(options_.workerId);
        failure->set_message(e.what());
        send(f);
      }
      std::lock_guard<std::mutex> lock(mutex_);
      busyTask_.clear();
      busyJob_.clear();
      ++tasksDone_;
    }
  }

  PipeWorkerOptions options_;
  TaskRunner runner_;
  std::mutex mutex_, writeMutex_;
  std::condition_variable wake_;
  std::deque<proto::RenderTask> queue_;
  std::set<std::string> canceledJobs_;
  std::string busyTask_, busyJob_;
  std::atomic<bool> cancelBusy_{false};
  uint64_t tasksDone_ = 0;
  bool inputClosed_ = false, stopping_ = false;
};

}  // namespace

int runPipeWorker(const PipeWorkerOptions& options) { return PipeWorker(options).run(); }

}  // namespace tessera
