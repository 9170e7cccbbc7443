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

}  // namespace tessera
