#include "embedded_queue.h"
#include "log.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <thread>

#include "framing.h"

namespace tessera {

EmbeddedQueue::EmbeddedQueue(EmbeddedQueueOptions options) : options_(std::move(options)) {
  if (options_.workers < 0) options_.workers = 0;
  if (options_.threadsPerWorker <= 0 && options_.workers > 0)
    options_.threadsPerWorker = std::max(1, int(std::thread::hardware_concurrency()) / options_.workers);
}

EmbeddedQueue::~EmbeddedQueue() { stop(); }

void EmbeddedQueue::start(Listener* listener) {
  listener_ = listener;
  // Writing to a worker that just died must not kill the server.
  ::signal(SIGPIPE, SIG_IGN);
  std::lock_guard<std::mutex> lock(mutex_);
  for (int i = 0; i < options_.workers; ++i) {
    workers_.push_back(std::make_unique<Worker>());
    workers_.back()->slot = i;
    spawn(*workers_.back());
  }
  monitor_ = std::thread([this] { monitorLoop(); });
}

void EmbeddedQueue::spawn(Worker& w) {
  int toChild[2], fromChild[2];
  if (::pipe2(toChild, O_CLOEXEC) != 0) return;
  if (::pipe2(fromChild, O_CLOEXEC) != 0) {
    ::close(toChild[0]);
    ::close(toChild[1]);
    return;
  }
  w.id = "local-" + std::to_string(w.slot);
  const std::string threads = std::to_string(options_.threadsPerWorker);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(toChild[0], STDIN_FILENO);
    ::dup2(fromChild[1], STDOUT_FILENO);
    ::setpgid(0, 0);  // a terminal's Ctrl-C goes to the server, which stops its workers itself
    const char* argv[] = {options_.workerBinary.c_str(), "--pipe", "--data", options_.dataDir.c_str(), "--threads",
                          threads.c_str(), "--worker-id", w.id.c_str(), nullptr};
    ::execv(argv[0], const_cast<char* const*>(argv));
    logging::error(std::string("cannot start ") + argv[0]);
    ::_exit(127);
  }
  ::close(toChild[0]);
  ::close(fromChild[1]);
  if (pid < 0) {
    ::close(toChild[1]);
    ::close(fromChild[0]);
    return;
  }
  w.pid = pid;
  w.toWorker = toChild[1];
  w.fromWorker = fromChild[0];
  w.alive = true;
  w.lastHeard = Clock::now();
  w.busyTask.clear();
  if (w.reader.joinable()) w.reader.detach();
  w.reader = std::thread([this, ptr = &w, pid] { readLoop(ptr, pid); });
}

void EmbeddedQueue::readLoop(Worker* w, pid_t pid) {
  const int fd = w->fromWorker;
  for (;;) {
    proto::WorkerToServer m;
    if (!readFrame(fd, m)) break;
    bool capacity = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (w->pid != pid) return;
      w->lastHeard = Clock::now();
      auto drop = [&](const std::string& taskId) {
        if (w->busyTask == taskId) w->busyTask.clear();  // heartbeats are a second apart: do not wait for the next
        auto it = std::find_if(w->held.begin(), w->held.end(), [&](const HeldTask& h) { return h.task.task_id() == taskId; });
        if (it != w->held.end()) w->held.erase(it);
        capacity = true;
      };
      if (m.has_hello()) {
        w->threads = m.hello().threads();
        capacity = true;
      } else if (m.has_heartbeat()) {
        w->busyTask = m.heartbeat().busy_task_id();
        w->tasksDone = m.heartbeat().tasks_done();
      } else if (m.has_result()) {
        drop(m.result().task_id());
        ++w->tasksDone;
      } else if (m.has_failure()) {
        drop(m.failure().task_id());
      }
    }
    if (m.has_result()) listener_->onResult(m.result());
    if (m.has_failure()) listener_->onFailure(m.failure());
    if (capacity) listener_->onCapacity();
  }
  workerGone(w, pid, "worker process exited");
}

void EmbeddedQueue::workerGone(Worker* w, pid_t pid, const std::string& why) {
  std::vector<HeldTask> lost;
  int status = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (w->pid != pid || !w->alive) return;
    w->alive = false;
    lost.swap(w->held);
    ::close(w->toWorker);
    ::close(w->fromWorker);
    w->toWorker = w->fromWorker = -1;
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  std::string detail = why;
  if (WIFSIGNALED(status)) detail += " (signal " + std::to_string(WTERMSIG(status)) + ")";
  else if (WIFEXITED(status)) detail += " (exit " + std::to_string(WEXITSTATUS(status)) + ")";
  if (!stopping_) logging::warn(detail + "; restarting it", {{"worker", w->id}});
  for (size_t i = 0; i < lost.size(); ++i) listener_->onTaskLost(lost[i].task.task_id(), i == 0, detail);
  if (stopping_) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++w->restarts;
    spawn(*w);
  }
  listener_->onCapacity();
}

void EmbeddedQueue::monitorLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    stopCv_.wait_for(lock, std::chrono::milliseconds(250));
    if (stopping_) break;
    const auto now = Clock::now();
    for (auto& w : workers_) {
      // A worker that says nothing (no heartbeat, no result) for a whole lease is hung: kill it;
      // its reader then sees the pipe close and reports its tasks lost.
      if (w->alive && std::chrono::duration<double>(now - w->lastHeard).count() > options_.leaseSeconds) {
        logging::warn("silent for " + std::to_string(int(options_.leaseSeconds + 0.5)) + " s: killing it", {{"worker", w->id}});
        ::kill(w->pid, SIGKILL);
        w->lastHeard = now;
      }
    }
  }
}

void EmbeddedQueue::stop() {
  if (stopping_.exchange(true)) return;
  stopCv_.notify_all();
  if (monitor_.joinable()) monitor_.join();
  std::vector<std::thread> readers;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& w : workers_) {
      if (w->alive) {
        ::close(w->toWorker);  // EOF: the worker exits by itself
        w->toWorker = -1;
        ::kill(w->pid, SIGTERM);
      }
      if (w->reader.joinable()) readers.push_back(std::move(w->reader));
    }
  }
  for (auto& t : readers) t.join();
}

size_t EmbeddedQueue::freeSlots() const {
  std::lock_guard<std::mutex> lock(mutex_);
  size_t free = 0;
  for (const auto& w : workers_)
    if (w->alive && w->held.size() < size_t(options_.tasksPerWorker)) free += size_t(options_.tasksPerWorker) - w->held.size();
  return free;
}

bool EmbeddedQueue::submit(const proto::RenderTask& task) {
  std::lock_guard<std::mutex> lock(mutex_);
  Worker* best = nullptr;
  for (auto& w : workers_)
    if (w->alive && w->held.size() < size_t(options_.tasksPerWorker) && (!best || w->held.size() < best->held.size()))
      best = w.get();
  if (!best) return false;
  proto::ServerToWorker m;
  *m.mutable_task() = task;
  best->held.push_back({task});
  if (writeFrame(best->toWorker, m)) return true;
  best->held.pop_back();  // the worker is dying; its reader restarts it
  return false;
}

void EmbeddedQueue::cancelJob(const std::string& jobId) {
  std::lock_guard<std::mutex> lock(mutex_);
  proto::ServerToWorker m;
  m.mutable_cancel()->set_job_id(jobId);
  for (auto& w : workers_) {
    if (!w->alive) continue;
    w->held.erase(std::remove_if(w->held.begin(), w->held.end(), [&](const HeldTask& h) { return h.task.job_id() == jobId; }),
                  w->held.end());
    writeFrame(w->toWorker, m);
  }
}

std::vector<WorkerInfo> EmbeddedQueue::workers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<WorkerInfo> out;
  const auto now = Clock::now();
  for (const auto& w : workers_) {
    WorkerInfo i;
    i.id = w->id;
    i.host = "localhost";
    i.pid = uint32_t(w->pid);
    i.threads = w->threads;
    i.alive = w->alive;
    i.secondsSinceHeartbeat = std::chrono::duration<double>(now - w->lastHeard).count();
    i.busyTask = w->busyTask;
    i.tasksDone = w->tasksDone;
    i.tasksHeld = w->held.size();
    i.restarts = w->restarts;
    out.push_back(i);
  }
  return out;
}

std::vector<pid_t> EmbeddedQueue::workerPids() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<pid_t> out;
  for (const auto& w : workers_)
    if (w->alive) out.push_back(w->pid);
  return out;
}

}  // namespace tessera
