#include "job.h"

#include <algorithm>
#include <cstdlib>

namespace tessera {

namespace {
struct RectsOf {
  const TileGrid& grid;
  TileRect operator()(size_t i) const { return grid.rect(uint32_t(i)); }
};
}  // namespace

double Job::elapsedSeconds() const {
  double e = elapsedBefore;
  if (clockRunning) e += std::chrono::duration<double>(std::chrono::steady_clock::now() - runningSince).count();
  return e;
}

JobStatus Job::status() const {
  JobStatus s;
  s.id = id;
  s.spec = spec;
  s.state = state;
  s.error = error;
  s.samplesDone = samplesDone();
  s.samplesSaved = samplesSaved->load();
  s.passesDone = passesComplete;
  s.passesTotal = passes.size();
  s.tilesDone = tasksAccepted;
  s.tilesTotal = taskCount();
  s.elapsedSeconds = elapsedSeconds();
  s.nonFiniteSamples = nonFiniteSamples;
  s.duplicatesDropped = duplicates;
  if (!tileProgress.empty()) {
    s.errorEstimate = errorEstimate();
    s.samplesMean = meanSamples();
    s.tilesActive = tilesActive();
    if (!isTerminal(state)) s.etaSeconds = etaSeconds();
  } else {
    // Ended (its tiles released): what its end event recorded.
    s.errorEstimate = endErrorEstimate;
    for (auto e = events.rbegin(); e != events.rend(); ++e)
      if (e->ends()) {
        s.samplesMean = e->samplesMean;
        break;
      }
  }
  if (tileProgress.empty() && !isTerminal(state)) s.tilesActive = tiles.count();  // none started
  if (state == JobState::Done) s.stopReason = stopReasonName(stopReason);
  return s;
}

void Job::prepareTiles() {
  if (!tileProgress.empty()) return;
  tileProgress.reserve(tiles.count());
  for (uint32_t i = 0; i < tiles.count(); ++i) tileProgress.emplace_back(tiles.rect(i));
  rebuildReady();
}

void Job::rebuildReady() {
  ready.clear();
  if (!adaptive()) return;
  for (uint32_t t = 0; t < tileProgress.size(); ++t)
    if (mayDispatchNext(t)) ready.insert({tileProgress[t].rendered, t});
}

bool Job::mayDispatchNext(uint32_t tile) const {
  const TileProgress& t = tileProgress[tile];
  if (!wantsPass(t, passes.size())) return false;
  const size_t choosing = allowancePass(passes, stopping);
  return stopping.allowanceChosen() || choosing == SIZE_MAX || t.rendered <= choosing;
}

void Job::chooseAllowanceIfDue() {
  const size_t choosing = allowancePass(passes, stopping);
  if (!adaptive() || stopping.allowanceChosen() || choosing == SIZE_MAX || tileProgress.empty()) return;
  for (const TileProgress& t : tileProgress)
    if (t.rendered != choosing + 1) return;  // not every tile has its first minSamples yet
  chooseAllowance(stopping, tileProgress, RectsOf{tiles}, stopPoints(passes, stopping.minSamples));
  for (uint32_t i = 0; i < tileProgress.size(); ++i) decideStops(tileProgress[i], tiles.rect(i), passes[choosing].end, stopping);
  rebuildReady();
}

StopReason Job::reasonAtTheEnd() const {
  if (!adaptive() || tileProgress.empty()) return StopReason::Samples;
  return everyBlockMetTheTarget(tileProgress, RectsOf{tiles}) ? StopReason::TargetError : StopReason::Samples;
}

void Job::releaseTiles() {
  std::vector<TileProgress>().swap(tileProgress);
  ready.clear();
  deaths.clear();
  wrongResults.clear();
}

uint32_t Job::passesCompleteNow() const {
  if (tileProgress.empty()) return passesComplete;
  // The least any tile still rendering has done; once none is, the most any did.
  uint32_t least = UINT32_MAX, most = 0;
  for (const TileProgress& t : tileProgress) {
    most = std::max(most, t.rendered);
    if (wantsPass(t, passes.size())) least = std::min(least, t.rendered);
  }
  return least == UINT32_MAX ? most : least;
}

double Job::errorEstimate() const {
  return tileProgress.empty() ? endErrorEstimate : imageErrorEstimate(tileProgress, RectsOf{tiles});
}

double Job::etaSeconds() const {
  if (tileProgress.empty() || samplesAccepted == 0) return -1.0;
  const double elapsed = elapsedSeconds();
  if (elapsed <= 0.0) return -1.0;
  const double pixels = double(tiles.width) * tiles.height;
  const double left = remainingSamples(tileProgress, RectsOf{tiles}, passes, stopping) * pixels;
  double eta = left / (double(samplesAccepted) / elapsed);
  if (spec.timeLimitSeconds > 0) eta = std::min(eta, std::max(0.0, spec.timeLimitSeconds - elapsed));
  return eta;
}

double Job::meanSamples() const {
  if (tileProgress.empty()) return samplesDone();
  double samples = 0.0;
  for (size_t i = 0; i < tileProgress.size(); ++i)
    forEachDecisionBlock(tiles.rect(uint32_t(i)), [&](size_t b, const TileRect& r) {
      for (int h = 0; h < 2; ++h) {
        const uint32_t c = tileProgress[i].blocks[b].counted[h];
        if (c) samples += double(passes[c - 1].end) * halfPixels(r, h);
      }
    });
  return samples / (double(tiles.width) * tiles.height);
}

size_t Job::tilesActive() const {
  if (tileProgress.empty()) return tiles.count();  // none started
  size_t n = 0;
  for (const TileProgress& t : tileProgress) n += wantsPass(t, passes.size()) ? 1 : 0;
  return n;
}

size_t Job::bytesHeld() const {
  // A std::map / std::set node: the value and about four words of links.
  constexpr size_t kNode = 4 * sizeof(void*);
  size_t bytes = tileProgress.capacity() * sizeof(TileProgress) + passes.capacity() * sizeof(SampleRange);
  for (const TileProgress& t : tileProgress) bytes += t.blocks.capacity() * sizeof(BlockProgress) + 2 * sizeof(void*);
  bytes += ready.size() * (sizeof(TaskKey) + kNode);
  bytes += inFlight.size() * (sizeof(TaskKey) + kNode) + deaths.size() * (sizeof(TaskKey) + sizeof(int) + kNode);
  bytes += wrongResults.size() * (sizeof(TaskKey) + sizeof(int) + kNode);
  bytes += retry.size() * sizeof(TaskKey);
  for (const auto& [key, result] : early) bytes += sizeof(key) + kNode + result.ByteSizeLong();
  for (const JobEvent& e : events) bytes += sizeof(JobEvent) + e.job.capacity() + e.png.capacity() + e.error.capacity();
  for (const auto& [exposure, png] : previewPngs) bytes += exposure.size() + png.capacity() + kNode;
  return bytes;
}

std::string taskIdOf(const std::string& jobId, TaskKey key) {
  return jobId + "/" + std::to_string(key.first) + "/" + std::to_string(key.second);
}

bool parseTaskId(const std::string& taskId, std::string& jobId, TaskKey& key) {
  const size_t b = taskId.rfind('/');
  if (b == std::string::npos || b == 0) return false;
  const size_t a = taskId.rfind('/', b - 1);
  if (a == std::string::npos) return false;
  jobId = taskId.substr(0, a);
  char* end = nullptr;
  const unsigned long pass = std::strtoul(taskId.c_str() + a + 1, &end, 10);
  if (end != taskId.c_str() + b) return false;
  const unsigned long tile = std::strtoul(taskId.c_str() + b + 1, &end, 10);
  if (*end != '\0') return false;
  key = {uint32_t(pass), uint32_t(tile)};
  return true;
}

}  // namespace tessera
