#include "job.h"

#include <cstdlib>

namespace tessera {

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
  return s;
}

void Job::prepareTiles() {
  if (tilePasses.empty()) tilePasses.assign(tiles.count(), 0);
}

void Job::releaseTiles() {
  std::vector<uint32_t>().swap(tilePasses);
  deaths.clear();
}

size_t Job::bytesHeld() const {
  // A std::map / std::set node: the value and about four words of links.
  constexpr size_t kNode = 4 * sizeof(void*);
  size_t bytes = tilePasses.capacity() * sizeof(uint32_t) + passes.capacity() * sizeof(SampleRange);
  bytes += inFlight.size() * (sizeof(TaskKey) + kNode) + deaths.size() * (sizeof(TaskKey) + sizeof(int) + kNode);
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
