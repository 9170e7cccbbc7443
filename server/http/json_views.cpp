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
  j["error_estimate"] = s.errorEstimate >= 0 ? nlohmann::json(s.errorEstimate) : nlohmann::json(nullptr);
  j["eta_s"] = s.etaSeconds >= 0 ? nlohmann::json(s.etaSeconds) : nlohmann::json(nullptr);
  j["samples_mean"] = s.samplesMean;
  j["tiles_active"] = s.tilesActive;
  j["stop_reason"] = s.stopReason.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.stopReason);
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

namespace {
nlohmann::json knownOrNull(double v) { return v >= 0 ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json toJson(const JobEvent& e) {
  if (e.type == "progress") {
    nlohmann::json j = {{"job", e.job},
                        {"pass", e.pass},
                        {"passes", e.passes},
                        {"samples_per_pixel", e.samplesPerPixel},
                        {"samples_mean", e.samplesMean},
                        {"spp", e.spp},
                        {"elapsed_s", e.elapsedSeconds},
                        {"error_estimate", knownOrNull(e.errorEstimate)},
                        {"eta_s", knownOrNull(e.etaSeconds)},
                        {"tiles_done", e.tilesDone},
                        {"tiles_total", e.tilesTotal},
                        {"tiles_active", e.tilesActive}};
    if (e.targetError > 0) j["target_error"] = e.targetError;
    return j;
  }
  if (e.type == "preview")
    return {{"job", e.job}, {"pass", e.pass}, {"samples_per_pixel", e.samplesPerPixel}, {"png", e.png}};
  nlohmann::json j = {{"job", e.job}, {"state", e.type}, {"elapsed_s", e.elapsedSeconds},
                      {"samples_per_pixel", e.samplesPerPixel}};
  if (!e.error.empty()) j["error"] = e.error;
  if (!e.stopReason.empty()) j["stop_reason"] = e.stopReason;
  if (e.errorEstimate >= 0) j["error_estimate"] = e.errorEstimate;
  if (e.samplesMean > 0) j["samples_mean"] = e.samplesMean;
  return j;
}

}  // namespace tessera
