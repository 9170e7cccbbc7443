#pragma once
// A WorkQueue with no workers behind it: it records what the scheduler hands
// out and lets a test play the workers' part (a result, a failure, a loss),
// in whatever order the test needs. It holds `capacity` tasks at most, as a
// real backend's window does; answering a task frees its slot.
#include <algorithm>
#include <string>
#include <vector>

#include "queue/work_queue.h"

namespace tessera {

class FakeWorkQueue : public WorkQueue {
 public:
  explicit FakeWorkQueue(size_t capacity) : capacity_(capacity) {}

  void start(Listener* listener) override { listener_ = listener; }
  void stop() override {}
  size_t freeSlots() const override { return capacity_ > held_.size() ? capacity_ - held_.size() : 0; }
  bool submit(const proto::RenderTask& task) override {
    if (freeSlots() == 0) return false;
    dispatched.push_back(task);
    held_.push_back(task.task_id());
    return true;
  }
  void cancelJob(const std::string& jobId) override {
    canceledJobs.push_back(jobId);
    held_.erase(std::remove_if(held_.begin(), held_.end(),
                               [&](const std::string& t) { return t.compare(0, jobId.size() + 1, jobId + "/") == 0; }),
                held_.end());
  }
  std::vector<WorkerInfo> workers() const override { return {}; }
  std::string name() const override { return "fake"; }

  // More room (a worker joined): the scheduler is told, as a backend tells it.
  void setCapacity(size_t capacity) {
    capacity_ = capacity;
    listener_->onCapacity();
  }
  // A worker's answer to `task`: every pixel's sum is `value` per sample.
  void deliver(const proto::RenderTask& task, double value = 0.5) {
    release(task.task_id());
    listener_->onResult(resultFor(task, value));
  }
  void deliver(const proto::TaskResult& result) {
    release(result.task_id());
    listener_->onResult(result);
  }
  void fail(const proto::RenderTask& task, const std::string& message) {
    release(task.task_id());
    proto::TaskFailure f;
    f.set_task_id(task.task_id());
    f.set_job_id(task.job_id());
    f.set_worker_id("w1");
    f.set_message(message);
    listener_->onFailure(f);
  }
  void lose(const proto::RenderTask& task, bool wasRunning) {
    release(task.task_id());
    listener_->onTaskLost(task.task_id(), wasRunning, "worker w1 died");
  }

  static proto::TaskResult resultFor(const proto::RenderTask& task, double value) {
    proto::TaskResult r;
    r.set_task_id(task.task_id());
    r.set_job_id(task.job_id());
    r.set_worker_id("w1");
    r.set_pass_index(task.pass_index());
    r.set_tile_index(task.tile_index());
    r.set_live_blocks(task.live_blocks());  // as a worker does
    r.set_sample_begin(task.sample_begin());
    r.set_sample_end(task.sample_end());
    const size_t n = size_t(task.x1() - task.x0()) * (task.y1() - task.y0()) * 3;
    const double samples = task.sample_end() - task.sample_begin();
    for (size_t i = 0; i < n; ++i) {
      r.add_sum(value * samples);
      r.add_sum_squares(value * value * samples);
    }
    r.set_render_seconds(0.01);
    return r;
  }

  std::vector<proto::RenderTask> dispatched;  // every submit, in order
  std::vector<std::string> canceledJobs;

 private:
  void release(const std::string& taskId) {
    auto it = std::find(held_.begin(), held_.end(), taskId);
    if (it != held_.end()) held_.erase(it);
  }
  size_t capacity_;
  std::vector<std::string> held_;
  Listener* listener_ = nullptr;
};

}  // namespace tessera
