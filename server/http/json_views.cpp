#include "json_views.h"

namespace tessera {

nlohmann::json toJson(const JobStatus& s) {
  nlohmann::json j = s.spec.toJson();
  j["id"] = s.id;
  j["state"] = jobStateName(s.state);
  j["samples_done"] = s.samplesDone;
  j["samples_saved"] = s.samplesSaved;
  j["passes_done"] = s.passesDone;
  j["passes_total"] = s.passesTotal;
  j["tiles_done"] = s.tilesDone;
  j["tiles_total"] = s.tilesTotal;
  j["elapsed_s"] = s.elapsedSeconds;
  j["error"] = s.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.error);
  j["nonfinite_samples"] = s.nonFiniteSamples;
  j["duplicates_dropped"] = s.duplicatesDropped;
  return j;
}

nlohmann::json toJson(const WorkerInfo& w) {
  return {{"id", w.id},
          {"host", w.host},
          {"pid", w.pid},
          {"threads", w.threads},
          {"alive", w.alive},
          {"seconds_since_heartbeat", w.secondsSinceHeartbeat},
          {"busy_task", w.busyTask},
          {"tasks_done", w.tasksDone},
          {"tasks_held", w.tasksHeld},
          {"restarts", w.restarts}};
}

nlohmann::json toJson(const JobEvent& e) {
  if (e.type == "progress")
    return {{"job", e.job},
            {"pass", e.pass},
            {"passes", e.passes},
            {"samples_per_pixel", e.samplesPerPixel},
            {"spp", e.spp},
            {"elapsed_s", e.elapsedSeconds},
            {"error_estimate", e.errorEstimate},
            {"tiles_done", e.tilesDone},
            {"tiles_total", e.tilesTotal}};
  if (e.type == "preview")
    return {{"job", e.job}, {"pass", e.pass}, {"samples_per_pixel", e.samplesPerPixel}, {"png", e.png}};
  nlohmann::json j = {{"job", e.job}, {"state", e.type}, {"elapsed_s", e.elapsedSeconds},
                      {"samples_per_pixel", e.samplesPerPixel}};
  if (!e.error.empty()) j["error"] = e.error;
  return j;
}

}  // namespace tessera
