#include "job.h"

#include <cstdlib>

namespace tessera {

const char* jobStateName(JobState s) {
  switch (s) {
    case JobState::Queued: return "queued";
    case JobState::Running: return "running";
    case JobState::Done: return "done";
    case JobState::Failed: return "failed";
    default: return "canceled";
  }
}

bool isTerminal(JobState s) { return s == JobState::Done || s == JobState::Failed || s == JobState::Canceled; }

double Job::elapsedSeconds() const {
  double e = elapsedBefore;
  if (clockRunning) e += std::chrono::duration<double>(std::chrono::steady_clock::now() - runningSince).count();
  return e;
}

nlohmann::json Job::statusJson() const {
  nlohmann::json j = spec.toJson();
  j["id"] = id;
  j["state"] = jobStateName(state);
  j["samples_done"] = samplesDone();
  j["samples_saved"] = samplesSaved->load();
  j["passes_done"] = passesComplete;
  j["passes_total"] = passes.size();
  j["tiles_done"] = tasksAccepted;
  j["tiles_total"] = taskCount();
  j["elapsed_s"] = elapsedSeconds();
  j["error"] = error.empty() ? nlohmann::json(nullptr) : nlohmann::json(error);
  j["nonfinite_samples"] = nonFiniteSamples;
  j["duplicates_dropped"] = duplicates;
  return j;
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
