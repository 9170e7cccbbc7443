#pragma once
// One event of a job's stream (GET /api/v1/jobs/{id}/events), as plain
// values; http/json_views.h makes the event's JSON (docs/openapi.yaml's
// event schemas name the fields each type carries).
#include <cstdint>
#include <string>

namespace tessera {

struct JobEvent {
  std::string type;  // progress | preview | done | failed | canceled
  std::string job;
  // progress and preview: the pass that completed, and the samples per pixel then.
  uint32_t pass = 0;
  uint32_t samplesPerPixel = 0;  // every type
  // progress only.
  size_t passes = 0;
  uint32_t spp = 0;
  double errorEstimate = -1;  // negative: not known yet (before the second pass)
  double targetError = 0;     // 0: none
  double etaSeconds = -1;     // negative: not known
  double samplesMean = 0;     // samples per pixel over the image
  size_t tilesActive = 0;     // tiles still wanting passes
  uint64_t tilesDone = 0;
  size_t tilesTotal = 0;
  double elapsedSeconds = 0;  // progress and the end events
  std::string png;            // preview: the URL of the pass's image
  std::string error;          // failed (and any end with a reason)
  std::string stopReason;     // done: spp | target_error | time_limit

  bool ends() const { return type == "done" || type == "failed" || type == "canceled"; }
};

}  // namespace tessera
