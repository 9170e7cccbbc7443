#pragma once
// The one scheduler, whatever the queue backend: turns jobs into tasks
// (tile x progressive pass), hands them to the WorkQueue in order (priority,
// then FIFO, earlier passes first within a job), stitches results in pass
// order, re-dispatches lost tasks, fails a job whose task killed three
// workers, checkpoints at pass boundaries and publishes events. It answers in
// plain structs (JobStatus, SchedulerMetrics); http/json_views.h makes the
// JSON. Images are JobImages' (job_images.h).
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "job.h"
#include "job_images.h"
#include "job_store.h"
#include "queue/work_queue.h"

namespace tessera {

class AssetStore;

struct SchedulerMetrics {
  std::map<std::string, size_t> jobsByState;
  size_t tasksQueued = 0, tasksInFlight = 0;
  uint64_t samplesTotal = 0, duplicatesDropped = 0, tasksLost = 0;
  double samplesPerSecond = 0;
  std::vector<double> taskSecondsBuckets;  // upper bounds
  std::vector<uint64_t> taskSecondsCounts; // cumulative counts per bucket
  double taskSecondsSum = 0;
  uint64_t taskCount = 0;
  JobStore::Unwritten unwritten;  // checkpoints and images the disk refused, kept in memory
};

class Scheduler : public WorkQueue::Listener {
 public:
  static constexpr int kMaxWorkerDeathsPerTask = 3;
  // Results rendered for other blocks or samples than their task named
  // before the job fails (each one is dropped and the task sent again).
  static constexpr int kMaxWrongResultsPerTask = 3;

  Scheduler(WorkQueue& queue, JobStore& store, const AssetStore& assets);

  // Resumes persisted jobs (call before the queue starts).
  void restore();
  std::string submit(const JobSpec& spec);
  // false if the job does not exist; canceling a finished job changes nothing.
  bool cancel(const std::string& id);
  enum class PurgeResult { NotFound, NotEnded, Purged };
  // Forgets an ended job and removes its files (DELETE ?purge=1, retention).
  PurgeResult purge(const std::string& id);
  // Ended jobs whose end was written before `cutoff` (for --keep-jobs-days).
  std::vector<std::string> endedBefore(std::filesystem::file_time_type cutoff) const;

  std::optional<JobStatus> status(const std::string& id) const;
  std::vector<JobStatus> list() const;  // in submission order
  // JobImages::previewPng; nothing if the job does not exist.
  std::optional<std::vector<unsigned char>> previewPng(const std::string& id, float exposure);
  // JobImages::samplesPng; nothing if the job does not exist.
  std::optional<std::vector<unsigned char>> samplesPng(const std::string& id);
  // An EXR of the current mean (the final image once done).
  std::optional<std::string> imageExr(const std::string& id);
  // Job::bytesHeld: what the job costs the server's memory besides its film.
  std::optional<size_t> bytesHeld(const std::string& id) const;
  // Events from index `from` on; waits up to `timeout` for one. `terminal` is
  // set once the job's last event is in `out`.
  bool events(const std::string& id, size_t from, std::vector<JobEvent>& out, bool& terminal,
              std::chrono::milliseconds timeout);
  SchedulerMetrics metrics() const;
  // Ends every job past its time_limit_s (JobClock calls it a few times a second).
  void enforceTimeLimits();

  // WorkQueue::Listener
  void onResult(const proto::TaskResult& result) override;
  void onFailure(const proto::TaskFailure& failure) override;
  void onTaskLost(const std::string& taskId, bool wasRunning, const std::string& why) override;
  void onCapacity() override;

 private:
  std::shared_ptr<Job> makeJob(const std::string& id, const JobSpec& spec, uint64_t sequence);
  void dispatchLocked();
  bool nextTask(Job& job, TaskKey& key);
  proto::RenderTask taskFor(const Job& job, TaskKey key) const;
  void acceptLocked(Job& job, TaskKey key, const proto::TaskResult& result);
  // The progress and preview events of pass `pass` (1-based), just completed.
  void publishPassLocked(Job& job, uint32_t pass);
  // Ends the job done, with what it has, once it has run its time_limit_s.
  void enforceTimeLimitLocked(Job& job);
  // The one place a live job's state changes (job_state.h's table): writes
  // state.json; an end also stops its tasks, stores its film and final
  // image and publishes the end event. false (and nothing changed) for a
  // change the table does not allow.
  bool transitionLocked(Job& job, JobState to, std::string error = "");
  void finishLocked(Job& job, JobState state, std::string error);
  void publishLocked(Job& job, JobEvent event);
  // done | failed | canceled, with the job's elapsed time and samples now.
  static JobEvent endEvent(const Job& job);
  // The job's film for results: held from the first result until the job
  // ends, loaded from the checkpoint of a job resumed after a restart. Null
  // if that checkpoint cannot be read back (the job has failed then).
  Film* filmLocked(Job& job);

  WorkQueue& queue_;
  JobStore& store_;
  const AssetStore& assets_;
  mutable std::mutex mutex_;
  std::condition_variable eventsCv_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  JobImages images_;
  uint64_t nextSequence_ = 1;

  // Metrics.
  uint64_t samplesTotal_ = 0, duplicates_ = 0, tasksLost_ = 0;
  std::vector<double> bucketBounds_{0.01, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30};
  std::vector<uint64_t> bucketCounts_ = std::vector<uint64_t>(10, 0);
  double taskSecondsSum_ = 0;
  uint64_t taskCount_ = 0;
  std::deque<std::pair<std::chrono::steady_clock::time_point, uint64_t>> recentSamples_;
};

}  // namespace tessera
