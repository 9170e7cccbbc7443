#include "scheduler.h"
#include "progress_codec.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>

#include "log.h"
#include "service_error.h"
#include "storage/asset_store.h"
#include "storage/files.h"

namespace tessera {

namespace {

std::string newJobId() {
  static std::mt19937_64 rng{std::random_device{}()};
  static const char* hex = "0123456789abcdef";
  std::string id = "j";
  uint64_t x = rng();
  for (int i = 0; i < 15; ++i, x >>= 4) id += hex[x & 15];
  return id;
}

JobLimits unlimited() {
  JobLimits l;
  l.maxWidth = l.maxHeight = 1 << 20;
  l.maxSpp = 1u << 30;
  l.maxSamplesTotal = UINT64_MAX;
  return l;
}

}  // namespace

Scheduler::Scheduler(WorkQueue& queue, JobStore& store, const AssetStore& assets)
    : queue_(queue), store_(store), assets_(assets), images_(store) {}

std::shared_ptr<Job> Scheduler::makeJob(const std::string& id, const JobSpec& spec, uint64_t sequence) {
  auto job = std::make_shared<Job>();
  job->id = id;
  job->spec = spec;
  job->sequence = sequence;
  job->tiles = TileGrid(spec.width, spec.height, spec.tile);
  job->passes = passSchedule(spec.spp, spec.targetError > 0 ? PassGrowth::Fine : PassGrowth::Doubling);
  job->stopping.targetError = spec.targetError;
  // No per-tile state yet (prepareTiles, at the first dispatch) and no film
  // (filmLocked, at the first result).
  return job;
}

namespace {
const char* const kUnreadableCheckpoint = "its checkpoint cannot be read back from the server's disk";
}  // namespace

Film* Scheduler::filmLocked(Job& job) {
  if (job.film.width() > 0) return &job.film;
  if (!job.filmOnDisk) {
    job.film = Film(job.spec.width, job.spec.height, job.adaptive());
    return &job.film;
  }
  std::optional<Film> saved = images_.loadFilm(job);
  if (!saved) {
    // Going on with an empty film would lose the passes the tiles count as done.
    transitionLocked(job, JobState::Failed, kUnreadableCheckpoint);
    return nullptr;
  }
  job.film = std::move(*saved);
  return &job.film;
}

void Scheduler::restore() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (JobStore::Stored& s : store_.loadAll()) {
    try {
      nlohmann::json specJson = s.spec;
      const uint64_t sequence = specJson.value("sequence", uint64_t(0));
      specJson.erase("id");
      specJson.erase("sequence");
      // Persisted before the option existed: rendered (and to be finished)
      // without it, whatever today's default, so that its tiles agree.
      if (!specJson.contains("mis_compensation")) specJson["mis_compensation"] = false;
      const JobSpec spec = JobSpec::parse(specJson, unlimited(), assets_);
      auto job = makeJob(s.id, spec, sequence);
      nextSequence_ = std::max(nextSequence_, sequence + 1);
      if (s.hasCheckpoint) {
        // The film stays on disk until a result or an image request needs it.
        // Written before per-block decisions and the finer schedule (no pass
        // ends): every job's passes doubled, and its progress was per tile.
        const bool perTile = s.passEnds.empty();
        job->passes = perTile ? passSchedule(spec.spp, PassGrowth::Doubling) : passesFromEnds(s.passEnds, spec.spp);
        job->tileProgress =
            perTile && !s.progress.empty()
                ? decodeTileProgressBeforeBlocks(s.rendered, s.progress, job->tiles, job->passes.size(), job->adaptive())
                : decodeBlockProgress(s.rendered, s.progress, job->tiles, job->passes.size(), job->adaptive());
        job->filmOnDisk = true;
        job->nonFiniteSamples = s.nonFinite;
        job->samplesAccepted = s.samplesAccepted;
        if (s.allowance.size() == 2 && job->adaptive()) {
          job->stopping.allowance[0] = s.allowance[0];
          job->stopping.allowance[1] = s.allowance[1];
        }
        job->rebuildReady();
        job->chooseAllowanceIfDue();
        job->passesComplete = job->passesCompleteNow();
        for (const TileProgress& t : job->tileProgress) job->tasksAccepted += t.rendered;
        job->samplesSaved->store(job->samplesDone());
      }
      job->elapsedBefore = s.state.value("elapsed_s", 0.0);
      std::string state = s.state.value("state", "queued");
      const std::string stopReason = s.state.value("stop_reason", "spp");
      job->stopReason = stopReason == "time_limit"     ? StopReason::TimeLimit
                        : stopReason == "target_error" ? StopReason::TargetError
                                                       : StopReason::Samples;
      // A job stopped by its clock ended with what it had.
      if (state == "done" && job->tilesActive() > 0 && job->stopReason != StopReason::TimeLimit) {
        // state.json landed but the checkpoint it followed did not (a full
        // disk): the passes missing from disk are rendered again, to the same bits.
        logging::warn("it ended, but its checkpoint on disk holds " + std::to_string(job->passesComplete) + " of its " +
                          std::to_string(job->passes.size()) + " passes: rendering the rest again",
                      {{"job", s.id}});
        state = "queued";
      }
      if (state == "done" || state == "failed" || state == "canceled") {
        // Read back, not a transition: it ended before the restart.
        job->state = state == "done" ? JobState::Done : state == "failed" ? JobState::Failed : JobState::Canceled;
        job->error = s.state.value("error", "");
        // The same end event as it had before the restart (finishLocked).
        job->events.push_back(endEvent(*job));
        job->endErrorEstimate = job->events.back().errorEstimate;
        job->releaseTiles();
      }
      jobs_[job->id] = job;
      if (!isTerminal(job->state) && s.hasCheckpoint && job->tilesActive() == 0) {
        job->stopReason = job->reasonAtTheEnd();
        transitionLocked(*job, JobState::Done);
      }
      if (!isTerminal(job->state) && s.hasCheckpoint) enforceTimeLimitLocked(*job);
    } catch (const std::exception& e) {
      logging::error(std::string("cannot resume the job: ") + e.what(), {{"job", s.id}});
    }
  }
}

std::string Scheduler::submit(const JobSpec& spec) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string id;
  do id = newJobId();
  while (jobs_.count(id));
  auto job = makeJob(id, spec, nextSequence_++);
  store_.saveSpec(*job);
  store_.saveState(*job);
  jobs_[id] = job;
  dispatchLocked();
  return id;
}

bool Scheduler::cancel(const std::string& id) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return false;
    if (!isTerminal(it->second->state)) {
      transitionLocked(*it->second, JobState::Canceled);
      dispatchLocked();  // the workers' slots go to the next job now, not at the next result or submit
    }
  }
  store_.flush();  // the answer promises the cancel survives a restart
  return true;
}

Scheduler::PurgeResult Scheduler::purge(const std::string& id) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return PurgeResult::NotFound;
    if (!isTerminal(it->second->state)) return PurgeResult::NotEnded;
    jobs_.erase(it);
  }
  eventsCv_.notify_all();  // its streams end
  store_.remove(id);
  return PurgeResult::Purged;
}

std::vector<std::string> Scheduler::endedBefore(std::filesystem::file_time_type cutoff) const {
  std::vector<std::string> ended;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, job] : jobs_)
      if (isTerminal(job->state)) ended.push_back(id);
  }
  std::vector<std::string> old;
  for (const std::string& id : ended) {
    const auto written = store_.stateWritten(id);
    if (written && *written < cutoff) old.push_back(id);
  }
  return old;
}

bool Scheduler::nextTask(Job& job, TaskKey& key) {
  job.prepareTiles();
  auto available = [&](TaskKey k) {
    return k.first >= job.tileProgress[k.second].rendered && !job.early.count(k) && !job.inFlight.count(k);
  };
  while (!job.retry.empty()) {
    key = job.retry.front();
    job.retry.pop_front();
    if (available(key)) return true;
  }
  if (job.adaptive()) {
    while (!job.ready.empty()) {
      key = *job.ready.begin();
      job.ready.erase(job.ready.begin());
      if (available(key)) return true;
    }
    return false;
  }
  const size_t nTiles = job.tiles.count();
  while (job.cursor < job.taskCount()) {
    key = {uint32_t(job.cursor / nTiles), uint32_t(job.cursor % nTiles)};
    ++job.cursor;
    if (available(key)) return true;
  }
  return false;
}

proto::RenderTask Scheduler::taskFor(const Job& job, TaskKey key) const {
  const JobSpec& s = job.spec;
  proto::RenderTask t;
  t.set_task_id(taskIdOf(job.id, key));
  t.set_job_id(job.id);
  auto* scene = t.mutable_scene();
  scene->set_kind(proto::AssetRef::SCENE);
  scene->set_id(s.scene);
  if (auto info = assets_.scene(s.scene)) scene->set_file_name(info->fileName);
  if (!s.probe.empty()) {
    auto* probe = t.mutable_probe();
    probe->mutable_probe()->set_kind(proto::AssetRef::PROBE);
    probe->mutable_probe()->set_id(s.probe);
    if (auto info = assets_.probe(s.probe)) probe->mutable_probe()->set_file_name(info->fileName);
    probe->set_mapping(s.probeMapping);
    probe->set_rotation_deg(float(s.probeRotationDeg));
    probe->set_intensity(float(s.probeIntensity));
  }
  t.set_width(uint32_t(s.width));
  t.set_height(uint32_t(s.height));
  t.set_seed(s.seed);
  t.set_strategy(s.strategy);
  t.set_mis_heuristic(s.misHeuristic);
  t.set_sampler(s.sampler);
  t.set_max_depth(s.maxDepth);
  t.set_rr_depth(s.rrDepth);
  t.set_light_units(s.lightUnits);
  t.set_light_sampler(s.lightSampler);
  t.set_mis_compensation(s.misCompensation);
  t.set_triangle_sampling(s.triangleSampling);
  t.set_mis_allocation(s.misAllocation);
  const TileRect r = job.tiles.rect(key.second);
  t.set_x0(uint32_t(r.x0));
  t.set_y0(uint32_t(r.y0));
  t.set_x1(uint32_t(r.x1));
  t.set_y1(uint32_t(r.y1));
  // A target-error tile's next pass is handed out only once its last is
  // added: its blocks that go on are known.
  if (job.adaptive() && key.second < job.tileProgress.size())
    t.set_live_blocks(liveBlockMask(job.tileProgress[key.second]));
  t.set_sample_begin(job.passes[key.first].begin);
  t.set_sample_end(job.passes[key.first].end);
  if (s.camera) {
    proto::CameraOverride* c = t.mutable_camera();
    for (int i = 0; i < 3; ++i) {
      c->add_position(float(s.camera->position[size_t(i)]));
      c->add_look_at(float(s.camera->lookAt[size_t(i)]));
      c->add_up(float(s.camera->up[size_t(i)]));
    }
    c->set_yfov_deg(float(s.camera->yfovDeg));
  }
  t.set_pass_index(key.first);
  t.set_tile_index(key.second);
  auto d = job.deaths.find(key);
  t.set_attempt(d == job.deaths.end() ? 0 : uint32_t(d->second));
  return t;
}

void Scheduler::dispatchLocked() {
  size_t slots = queue_.freeSlots();
  if (slots == 0) return;
  std::vector<Job*> order;
  for (auto& [id, job] : jobs_)
    if (!isTerminal(job->state)) order.push_back(job.get());
  std::sort(order.begin(), order.end(), [](const Job* a, const Job* b) {
    return a->spec.priority != b->spec.priority ? a->spec.priority > b->spec.priority : a->sequence < b->sequence;
  });
  for (Job* job : order) {
    TaskKey key;
    while (slots > 0 && nextTask(*job, key)) {
      if (!queue_.submit(taskFor(*job, key))) {
        job->retry.push_front(key);
        return;
      }
      job->inFlight.insert(key);
      --slots;
      if (job->state == JobState::Queued) transitionLocked(*job, JobState::Running);
      if (!job->clockRunning) {
        job->clockRunning = true;
        job->runningSince = std::chrono::steady_clock::now();
      }
    }
    if (slots == 0) return;
  }
}

void Scheduler::acceptLocked(Job& job, TaskKey key, const proto::TaskResult& result) {
  TileResult tile;
  tile.rect = job.tiles.rect(key.second);
  tile.samples = job.passes[key.first];
  tile.sum.assign(result.sum().begin(), result.sum().end());
  tile.sumSquares.assign(result.sum_squares().begin(), result.sum_squares().end());
  tile.nonFinite = result.non_finite();
  TileProgress& progress = job.tileProgress[key.second];
  // Rendered for fewer blocks than this pass has, or for other samples (a
  // bug, a hostile worker): its zeros would count as samples. More blocks
  // than live (a worker that renders whole tiles) is fine: only the live
  // ones are added.
  bool covers = result.sample_end() == 0 ||  // from a worker that does not echo the range
                (result.sample_begin() == tile.samples.begin && result.sample_end() == tile.samples.end);
  for (size_t b = 0; b < progress.blocks.size() && covers; ++b)
    covers = !progress.blocks[b].rendering() || blockIsLive(result.live_blocks(), b);
  if (!covers) {
    if (++job.wrongResults[key] >= kMaxWrongResultsPerTask) {
      transitionLocked(job, JobState::Failed,
                       "tile " + std::to_string(key.second) + " of pass " + std::to_string(key.first) + " came back " +
                           std::to_string(kMaxWrongResultsPerTask) +
                           " times rendered for other blocks or samples than its task named (live_blocks, "
                           "sample_begin/end): a worker that does not follow the protocol");
      return;
    }
    logging::warn("result rendered for other blocks or samples than its task dropped",
                  {{"job", job.id}, {"task", result.task_id()}});
    job.retry.push_back(key);
    return;
  }
  Film* film = filmLocked(job);
  if (!film) return;
  uint64_t pixelsRendered = 0;
  forEachDecisionBlock(tile.rect, [&](size_t b, const TileRect& r) {
    if (progress.blocks[b].rendering()) pixelsRendered += r.pixelCount();
  });
  std::vector<PassError> error;
  try {
    error = film->add(tile, progress.countedNext());
  } catch (const std::invalid_argument& e) {
    // The film and the tile's progress disagree: a checkpoint that does not hold together.
    transitionLocked(job, JobState::Failed, std::string("its saved state does not hold together: ") + e.what());
    return;
  }
  applyPass(progress, tile.rect, error, tile.samples.end, job.stopping);
  if (job.adaptive()) {
    if (job.mayDispatchNext(key.second)) job.ready.insert({progress.rendered, key.second});
    job.chooseAllowanceIfDue();
  }
  job.nonFiniteSamples += tile.nonFinite;
  ++job.tasksAccepted;
  const uint64_t samples = pixelsRendered * tile.samples.count();
  job.samplesAccepted += samples;
  samplesTotal_ += samples;
  const auto now = std::chrono::steady_clock::now();
  recentSamples_.emplace_back(now, samples);
  while (!recentSamples_.empty() && now - recentSamples_.front().first > std::chrono::seconds(10)) recentSamples_.pop_front();
  // A later pass of this tile may already be waiting.
  auto next = job.early.find({progress.rendered, key.second});
  if (next != job.early.end()) {
    const proto::TaskResult waiting = std::move(next->second);
    const TaskKey nextKey = next->first;
    job.early.erase(next);
    acceptLocked(job, nextKey, waiting);
  }
}

void Scheduler::onResult(const proto::TaskResult& result) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string jobId;
  TaskKey key;
  if (!parseTaskId(result.task_id(), jobId, key)) return;
  auto it = jobs_.find(jobId);
  if (it == jobs_.end()) return;
  Job& job = *it->second;
  // Metrics count every rendered task, accepted or not.
  ++taskCount_;
  taskSecondsSum_ += result.render_seconds();
  for (size_t b = 0; b < bucketBounds_.size(); ++b)
    if (result.render_seconds() <= bucketBounds_[b]) ++bucketCounts_[b];
  if (key.first >= job.passes.size() || key.second >= job.tiles.count()) return;
  if (isTerminal(job.state)) {
    // Every task was accepted already: a late copy (a time-limited job's were canceled, not copies).
    if (job.state == JobState::Done && job.stopReason != StopReason::TimeLimit) {
      ++job.duplicates;
      ++duplicates_;
    }
    dispatchLocked();  // the worker that rendered it has a free slot
    return;
  }
  job.inFlight.erase(key);
  job.prepareTiles();  // a farm's result from before a restart may come before the first dispatch
  if (key.first < job.passesOf(key.second) || job.early.count(key) ||
      !wantsPass(job.tileProgress[key.second], job.passes.size())) {
    ++job.duplicates;  // already accepted (or a stopped tile's, never sent): never counted twice
    ++duplicates_;
    dispatchLocked();
    return;
  }
  const size_t expected = job.tiles.rect(key.second).pixelCount() * 3;
  if (size_t(result.sum_size()) != expected || size_t(result.sum_squares_size()) != expected) {
    logging::warn("malformed result dropped", {{"job", job.id}, {"task", result.task_id()}});
    job.retry.push_back(key);
    dispatchLocked();
    return;
  }
  if (key.first == job.passesOf(key.second)) acceptLocked(job, key, result);
  else job.early[key] = result;
  if (isTerminal(job.state)) {  // its checkpoint could not be read back: failed, its tiles released
    dispatchLocked();
    return;
  }

  const uint32_t complete = job.passesCompleteNow();
  if (job.passesComplete < complete) {
    // One checkpoint for all of them (it records the samples it saves): a
    // target-error job's boundary can jump several passes when its slowest tile stops.
    const uint32_t from = job.passesComplete;
    job.passesComplete = complete;
    try {
      job.checkpointTicket = store_.saveCheckpoint(job);
    } catch (const std::exception& e) {
      logging::error(std::string("checkpoint failed: ") + e.what(), {{"job", job.id}});
    }
    for (uint32_t pass = from + 1; pass <= complete; ++pass) publishPassLocked(job, pass);
    if (job.tilesActive() == 0) {
      job.stopReason = job.reasonAtTheEnd();
      transitionLocked(job, JobState::Done);
    }
  }
  if (!isTerminal(job.state)) enforceTimeLimitLocked(job);
  dispatchLocked();
}

void Scheduler::publishPassLocked(Job& job, uint32_t pass) {
  const uint32_t samples = job.passes[pass - 1].end;
  JobEvent progress;
  progress.type = "progress";
  progress.job = job.id;
  progress.pass = pass;
  progress.passes = job.passes.size();
  progress.samplesPerPixel = samples;
  progress.spp = job.spec.spp;
  progress.elapsedSeconds = job.elapsedSeconds();
  progress.errorEstimate = job.errorEstimate();
  progress.targetError = job.spec.targetError;
  progress.etaSeconds = job.etaSeconds();
  progress.samplesMean = job.meanSamples();
  progress.tilesActive = job.tilesActive();
  progress.tilesDone = job.tasksAccepted;
  progress.tilesTotal = job.taskCount();
  publishLocked(job, std::move(progress));
  JobEvent preview;
  preview.type = "preview";
  preview.job = job.id;
  preview.pass = pass;
  preview.samplesPerPixel = samples;
  preview.png = "/api/v1/jobs/" + job.id + "/image.png?pass=" + std::to_string(pass);
  publishLocked(job, std::move(preview));
}

void Scheduler::enforceTimeLimitLocked(Job& job) {
  if (isTerminal(job.state) || job.spec.timeLimitSeconds <= 0 || job.elapsedSeconds() < job.spec.timeLimitSeconds)
    return;
  job.stopReason = StopReason::TimeLimit;
  transitionLocked(job, JobState::Done);
}

void Scheduler::enforceTimeLimits() {
  std::lock_guard<std::mutex> lock(mutex_);
  bool ended = false;
  for (auto& [id, job] : jobs_) {
    if (isTerminal(job->state) || job->spec.timeLimitSeconds <= 0) continue;
    enforceTimeLimitLocked(*job);
    ended = ended || isTerminal(job->state);
  }
  if (ended) dispatchLocked();  // their slots go to the next job
}

bool Scheduler::transitionLocked(Job& job, JobState to, std::string error) {
  if (!canTransition(job.state, to)) {
    logging::error(std::string("cannot go from ") + jobStateName(job.state) + " to " + jobStateName(to) + " (ignored)",
                   {{"job", job.id}});
    return false;
  }
  if (!isTerminal(to)) {
    job.state = to;
    store_.saveState(job);
    return true;
  }
  finishLocked(job, to, std::move(error));
  return true;
}

void Scheduler::finishLocked(Job& job, JobState state, std::string error) {
  if (state == JobState::Done && job.film.width() == 0) {
    // A job that was complete on disk when the server started: its final image needs the film.
    std::optional<Film> saved = job.filmOnDisk ? images_.loadFilm(job) : std::nullopt;
    if (saved) {
      job.film = std::move(*saved);
    } else {
      state = JobState::Failed;
      error = kUnreadableCheckpoint;
    }
  }
  job.state = state;
  job.error = error;
  if (job.clockRunning) {
    job.elapsedBefore = job.elapsedSeconds();
    job.clockRunning = false;
  }
  job.inFlight.clear();
  job.retry.clear();
  job.early.clear();
  // A job its clock ended has tasks out: the workers drop them.
  if (state != JobState::Done || job.stopReason == StopReason::TimeLimit) queue_.cancelJob(job.id);
  job.previewPngs.clear();  // the last preview may predate the end
  try {
    if (state == JobState::Done) store_.saveFinalImage(job);
    // An ended job's film goes to disk and out of memory; a cancelled or
    // failed one may hold tiles of an unfinished pass, which its checkpoint
    // keeps (a done one's last checkpoint is its last pass already).
    if (job.film.width() > 0) {
      // So does one its clock stopped between passes.
      if (state != JobState::Done || job.stopReason == StopReason::TimeLimit)
        job.checkpointTicket = store_.saveCheckpoint(job);
      job.film = Film();
      job.filmOnDisk = true;
    }
    store_.saveState(job);
  } catch (const std::exception& e) {
    logging::error(std::string("cannot store the job: ") + e.what(), {{"job", job.id}});
  }
  JobEvent end = endEvent(job);  // before the tiles go: it records their estimate
  job.endErrorEstimate = end.errorEstimate;
  job.releaseTiles();
  publishLocked(job, std::move(end));
}

JobEvent Scheduler::endEvent(const Job& job) {
  JobEvent e;
  e.type = jobStateName(job.state);
  e.job = job.id;
  e.elapsedSeconds = job.elapsedSeconds();
  e.samplesPerPixel = job.samplesDone();
  e.error = job.error;
  if (job.state == JobState::Done) e.stopReason = stopReasonName(job.stopReason);
  if (!job.tileProgress.empty()) {
    e.errorEstimate = job.errorEstimate();
    e.samplesMean = job.meanSamples();
  }
  return e;
}

void Scheduler::publishLocked(Job& job, JobEvent event) {
  job.events.push_back(std::move(event));
  eventsCv_.notify_all();
}

void Scheduler::onFailure(const proto::TaskFailure& failure) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string jobId;
  TaskKey key;
  if (!parseTaskId(failure.task_id(), jobId, key)) return;
  auto it = jobs_.find(jobId);
  if (it == jobs_.end() || isTerminal(it->second->state)) return;
  transitionLocked(*it->second, JobState::Failed, "worker " + failure.worker_id() + " cannot render it: " + failure.message());
  dispatchLocked();
}

void Scheduler::onTaskLost(const std::string& taskId, bool wasRunning, const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string jobId;
  TaskKey key;
  if (!parseTaskId(taskId, jobId, key)) return;
  auto it = jobs_.find(jobId);
  if (it == jobs_.end() || isTerminal(it->second->state)) return;
  Job& job = *it->second;
  ++tasksLost_;
  job.inFlight.erase(key);
  job.prepareTiles();
  if (key.first < job.passesOf(key.second) || job.early.count(key)) return;
  if (wasRunning && ++job.deaths[key] >= kMaxWorkerDeathsPerTask) {
    transitionLocked(job, JobState::Failed,
                 "tile " + std::to_string(key.second) + " of pass " + std::to_string(key.first) + " killed its worker " +
                     std::to_string(kMaxWorkerDeathsPerTask) + " times (" + why + "); the scene may crash the renderer");
  } else {
    job.retry.push_back(key);
  }
  dispatchLocked();
}

void Scheduler::onCapacity() {
  std::lock_guard<std::mutex> lock(mutex_);
  dispatchLocked();
}

std::optional<JobStatus> Scheduler::status(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second->status();
}

std::vector<JobStatus> Scheduler::list() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<const Job*> order;
  for (const auto& [id, job] : jobs_) order.push_back(job.get());
  std::sort(order.begin(), order.end(), [](const Job* a, const Job* b) { return a->sequence < b->sequence; });
  std::vector<JobStatus> out;
  out.reserve(order.size());
  for (const Job* j : order) out.push_back(j->status());
  return out;
}

std::optional<size_t> Scheduler::bytesHeld(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second->bytesHeld();
}

std::optional<std::vector<unsigned char>> Scheduler::previewPng(const std::string& id, float exposure) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  const std::shared_ptr<Job> job = it->second;  // kept alive if it is purged while the lock is released
  return images_.previewPng(lock, job, exposure);
}

std::optional<std::vector<unsigned char>> Scheduler::samplesPng(const std::string& id) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  const std::shared_ptr<Job> job = it->second;
  return images_.samplesPng(lock, job);
}

std::optional<std::string> Scheduler::imageExr(const std::string& id) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  const std::shared_ptr<Job> job = it->second;
  return images_.exr(lock, job);
}

bool Scheduler::events(const std::string& id, size_t from, std::vector<JobEvent>& out, bool& terminal,
                       std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return false;
  std::shared_ptr<Job> job = it->second;
  eventsCv_.wait_for(lock, timeout, [&] { return job->events.size() > from; });
  for (size_t i = from; i < job->events.size(); ++i) out.push_back(job->events[i]);
  terminal = isTerminal(job->state) && !job->events.empty() && job->events.back().ends();
  return true;
}

SchedulerMetrics Scheduler::metrics() const {
  std::lock_guard<std::mutex> lock(mutex_);
  SchedulerMetrics m;
  for (const char* s : {"queued", "running", "done", "failed", "canceled"}) m.jobsByState[s] = 0;
  for (const auto& [id, job] : jobs_) {
    ++m.jobsByState[jobStateName(job->state)];
    if (isTerminal(job->state)) continue;
    m.tasksInFlight += job->inFlight.size();
    // A target-error job's later passes are not known yet: only the ready ones count.
    m.tasksQueued += job->adaptive() ? job->ready.size() + job->retry.size()
                                     : job->taskCount() - job->tasksAccepted - job->inFlight.size() - job->early.size();
  }
  m.samplesTotal = samplesTotal_;
  m.duplicatesDropped = duplicates_;
  m.tasksLost = tasksLost_;
  const auto now = std::chrono::steady_clock::now();
  uint64_t recent = 0;
  for (const auto& [t, n] : recentSamples_)
    if (now - t < std::chrono::seconds(10)) recent += n;
  m.samplesPerSecond = double(recent) / 10.0;
  m.taskSecondsBuckets = bucketBounds_;
  m.taskSecondsCounts = bucketCounts_;
  m.taskSecondsSum = taskSecondsSum_;
  m.taskCount = taskCount_;
  m.unwritten = store_.unwritten();
  return m;
}

}  // namespace tessera
