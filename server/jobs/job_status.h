#pragma once
// What GET /api/v1/jobs/{id} reports of a job, as plain values: the scheduler
// fills it under its lock, the HTTP layer turns it into JSON (http/json_views.h).
#include <cstdint>
#include <string>

#include "job_spec.h"
#include "job_state.h"

namespace tessera {

struct JobStatus {
  std::string id;
  JobSpec spec;
  JobState state = JobState::Queued;
  std::string error;  // empty unless failed
  uint32_t samplesDone = 0, samplesSaved = 0;
  uint32_t passesDone = 0;
  size_t passesTotal = 0;
  uint64_t tilesDone = 0;   // tasks accepted (tile x pass)
  size_t tilesTotal = 0;    // tasks in all
  double elapsedSeconds = 0;
  uint64_t nonFiniteSamples = 0, duplicatesDropped = 0;
  double errorEstimate = -1;  // negative: not known (before the second pass, or the tiles not in memory)
  double etaSeconds = -1;     // negative: not known (or ended)
  double samplesMean = 0;     // samples per pixel over the image
  size_t tilesActive = 0;
  std::string stopReason;     // done: spp | target_error | time_limit
};

}  // namespace tessera
