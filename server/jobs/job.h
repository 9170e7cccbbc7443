#pragma once
// One job's state inside the scheduler: its spec, tile grid and pass
// schedule, the Film that stitches the results, and what is in flight.
#include <atomic>
#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "job_spec.h"
#include "render/film.h"
#include "render/tiling.h"
#include "tessera.pb.h"

namespace tessera {

enum class JobState { Queued, Running, Done, Failed, Canceled };
const char* jobStateName(JobState s);
bool isTerminal(JobState s);

struct JobEvent {
  std::string type;  // progress | preview | done | failed | canceled
  nlohmann::json data;
};

// (pass, tile): a task of the job.
using TaskKey = std::pair<uint32_t, uint32_t>;

struct Job {
  std::string id;
  JobSpec spec;
  JobState state = JobState::Queued;
  std::string error;
  uint64_t sequence = 0;  // FIFO order within a priority

  std::vector<TileRect> tiles;
  std::vector<SampleRange> passes;
  // Held in memory only while it is needed (52 bytes a pixel): empty until
  // the first result, and again once the job has ended, when it is on disk
  // (filmOnDisk) and reloaded for an image request. Scheduler::filmLocked.
  Film film;
  bool filmOnDisk = false;
  uint64_t checkpointTicket = 0;  // the store's write of the latest checkpoint (0: on disk at start)
  uint64_t nonFiniteSamples = 0;
  // Passes already added to the film, per tile: results are added to a tile
  // strictly in pass order, so the sums are the same bits however they arrive.
  std::vector<uint32_t> tilePasses;
  std::map<TaskKey, proto::TaskResult> early;  // results waiting for an earlier pass of their tile
  std::set<TaskKey> inFlight;
  std::deque<TaskKey> retry;                   // lost tasks to hand out again first
  std::map<TaskKey, int> deaths;               // workers that died rendering this task
  size_t cursor = 0;                           // next pass-major task index to hand out
  uint32_t passesComplete = 0;                 // passes finished for every tile
  uint64_t tasksAccepted = 0, duplicates = 0;
  // Samples per pixel in the checkpoint on disk: what a SIGKILL now would
  // keep. Set by the store's writer thread, hence atomic and shared.
  std::shared_ptr<std::atomic<uint32_t>> samplesSaved = std::make_shared<std::atomic<uint32_t>>(0);

  double elapsedBefore = 0;  // seconds run before the last (re)start
  std::chrono::steady_clock::time_point runningSince;
  bool clockRunning = false;

  std::vector<JobEvent> events;
  // The PNG of the latest pass, per exposure, encoded once.
  uint32_t previewPass = UINT32_MAX;
  std::map<std::string, std::vector<unsigned char>> previewPngs;

  size_t taskCount() const { return tiles.size() * passes.size(); }
  uint32_t samplesDone() const { return passesComplete == 0 ? 0 : passes[passesComplete - 1].end; }
  double elapsedSeconds() const;
  nlohmann::json statusJson() const;
};

std::string taskIdOf(const std::string& jobId, TaskKey key);
bool parseTaskId(const std::string& taskId, std::string& jobId, TaskKey& key);

}  // namespace tessera
