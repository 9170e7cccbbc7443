#pragma once
// One job's state inside the scheduler: its spec, tile grid and pass
// schedule, the Film that stitches the results, and what is in flight.
// A queued job holds only its spec and a few counters: everything kept per
// tile is made when it is first dispatched (Job::prepareTiles).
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

#include "job_event.h"
#include "job_spec.h"
#include "job_state.h"
#include "job_status.h"
#include "render/adaptive_sampling.h"
#include "render/film.h"
#include "render/tiling.h"
#include "tessera.pb.h"
#include "tile_grid.h"

namespace tessera {

// (pass, tile): a task of the job.
using TaskKey = std::pair<uint32_t, uint32_t>;

struct Job {
  std::string id;
  JobSpec spec;
  JobState state = JobState::Queued;
  std::string error;
  uint64_t sequence = 0;  // FIFO order within a priority

  TileGrid tiles;
  std::vector<SampleRange> passes;  // 1, 1, 2, 4, ...: at most 31 of them
  // Held in memory only while it is needed (52 bytes a pixel): empty until
  // the first result, and again once the job has ended, when it is on disk
  // (filmOnDisk) and reloaded for an image request. Scheduler::filmLocked.
  Film film;
  bool filmOnDisk = false;
  uint64_t checkpointTicket = 0;  // the store's write of the latest checkpoint (0: on disk at start)
  uint64_t nonFiniteSamples = 0;
  // Each tile's passes added to the film (`rendered`) and, per 8x8 block,
  // which halves still count and their estimates (adaptive_sampling.h):
  // results are added to a tile strictly in pass order, so the sums and the
  // decisions are the same bits however they arrive. Empty while the job is
  // queued and again once it has ended (prepareTiles, releaseTiles): about 32
  // bytes a tile and 28 a block (under half a byte a pixel).
  std::vector<TileProgress> tileProgress;
  // A target-error job's next passes, (pass, tile) in pass-major order: a
  // tile's next pass is known to be wanted only once its last one is added.
  std::set<TaskKey> ready;
  StoppingRule stopping;             // from the spec, and the allowance once chosen (checkpointed)
  StopReason stopReason = StopReason::Samples;  // why a done job ended
  double endErrorEstimate = -1;  // the estimate when it ended (its tiles released then)
  std::map<TaskKey, proto::TaskResult> early;  // results waiting for an earlier pass of their tile
  std::set<TaskKey> inFlight;
  std::deque<TaskKey> retry;                   // lost tasks to hand out again first
  std::map<TaskKey, int> deaths;               // workers that died rendering this task
  std::map<TaskKey, int> wrongResults;         // results rendered for other blocks or samples
  size_t cursor = 0;                           // next pass-major task index to hand out
  uint32_t passesComplete = 0;                 // passes finished for every tile
  uint64_t tasksAccepted = 0, duplicates = 0;
  uint64_t samplesAccepted = 0;  // pixel samples rendered into the film (counted or not)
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

  size_t taskCount() const { return tiles.count() * passes.size(); }
  // Makes the per-tile state at the first dispatch or result (a no-op after).
  void prepareTiles();
  // An ended job needs no per-tile state: its checkpoint has it.
  void releaseTiles();
  // Passes accepted for `tile`; 0 before prepareTiles.
  uint32_t passesOf(uint32_t tile) const { return tileProgress.empty() ? 0 : tileProgress[tile].rendered; }
  bool adaptive() const { return stopping.adaptive(); }
  // Passes every tile has rendered or stopped before: a pass boundary of the job.
  uint32_t passesCompleteNow() const;
  // imageErrorEstimate over the tiles; negative before the second pass.
  double errorEstimate() const;
  // Seconds to the end at the job's own rate so far; negative if unknown.
  double etaSeconds() const;
  // Samples per pixel over the whole image.
  double meanSamples() const;
  size_t tilesActive() const;
  // For a target-error job: every tile in `ready` that wants its next pass
  // and may have it (mayDispatchNext), after a restart or the allowance.
  void rebuildReady();
  // Whether a target-error tile's next pass may go out: it wants one, and
  // past the allowance's pass only once the allowance is chosen.
  bool mayDispatchNext(uint32_t tile) const;
  // Once every tile has its first minSamples: chooses the allowance, takes
  // that pass's decisions and puts the tiles that go on in `ready`.
  void chooseAllowanceIfDue();
  // Why a job whose tiles all finished ended: every tile stopped by the target, or some reached the cap.
  StopReason reasonAtTheEnd() const;
  // What the job holds in memory beyond its fixed-size fields: per-tile and
  // per-task containers, events and cached PNGs (the film counted apart: it
  // is there only while results come). What a queued job costs the server.
  size_t bytesHeld() const;
  uint32_t samplesDone() const { return passesComplete == 0 ? 0 : passes[passesComplete - 1].end; }
  double elapsedSeconds() const;
  JobStatus status() const;
};

std::string taskIdOf(const std::string& jobId, TaskKey key);
bool parseTaskId(const std::string& taskId, std::string& jobId, TaskKey& key);

}  // namespace tessera
