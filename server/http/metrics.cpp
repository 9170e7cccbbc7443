#include "metrics.h"

#include <sstream>

namespace tessera {

std::string prometheusMetrics(const SchedulerMetrics& m, const std::vector<WorkerInfo>& workers, const std::string& queue) {
  std::ostringstream o;
  o << "# HELP tessera_jobs Jobs by state.\n# TYPE tessera_jobs gauge\n";
  for (const auto& [state, n] : m.jobsByState) o << "tessera_jobs{state=\"" << state << "\"} " << n << "\n";
  o << "# HELP tessera_tasks_queued Tasks not yet handed to a worker.\n# TYPE tessera_tasks_queued gauge\n"
    << "tessera_tasks_queued " << m.tasksQueued << "\n";
  o << "# HELP tessera_tasks_in_flight Tasks held by workers.\n# TYPE tessera_tasks_in_flight gauge\n"
    << "tessera_tasks_in_flight " << m.tasksInFlight << "\n";
  o << "# HELP tessera_samples_per_second Samples accepted per second over the last 10 s.\n"
       "# TYPE tessera_samples_per_second gauge\n"
    << "tessera_samples_per_second " << m.samplesPerSecond << "\n";
  o << "# HELP tessera_samples_total Samples accepted.\n# TYPE tessera_samples_total counter\n"
    << "tessera_samples_total " << m.samplesTotal << "\n";
  o << "# HELP tessera_duplicate_results_total Results for tasks already accepted (dropped).\n"
       "# TYPE tessera_duplicate_results_total counter\n"
    << "tessera_duplicate_results_total " << m.duplicatesDropped << "\n";
  o << "# HELP tessera_tasks_lost_total Tasks lost with a dead or silent worker and handed out again.\n"
       "# TYPE tessera_tasks_lost_total counter\n"
    << "tessera_tasks_lost_total " << m.tasksLost << "\n";
  size_t alive = 0;
  for (const WorkerInfo& w : workers) alive += w.alive ? 1 : 0;
  o << "# HELP tessera_workers_connected Workers alive.\n# TYPE tessera_workers_connected gauge\n"
    << "tessera_workers_connected{queue=\"" << queue << "\"} " << alive << "\n";
  o << "# HELP tessera_unwritten_files Checkpoints and final images the data disk refused, kept in memory until a "
       "write lands.\n# TYPE tessera_unwritten_files gauge\n"
    << "tessera_unwritten_files " << m.unwritten.files << "\n";
  o << "# HELP tessera_unwritten_bytes Bytes of those files.\n# TYPE tessera_unwritten_bytes gauge\n"
    << "tessera_unwritten_bytes " << m.unwritten.bytes << "\n";
  o << "# HELP tessera_write_retries_total Retries of refused writes: written, refused again, or not tried for want "
       "of room.\n# TYPE tessera_write_retries_total counter\n"
    << "tessera_write_retries_total{outcome=\"written\"} " << m.unwritten.retriesWritten << "\n"
    << "tessera_write_retries_total{outcome=\"refused\"} " << m.unwritten.retriesRefused << "\n"
    << "tessera_write_retries_total{outcome=\"no_room\"} " << m.unwritten.retriesWithoutRoom << "\n";
  o << "# HELP tessera_task_duration_seconds Render time of a task on its worker.\n"
       "# TYPE tessera_task_duration_seconds histogram\n";
  for (size_t i = 0; i < m.taskSecondsBuckets.size(); ++i)
    o << "tessera_task_duration_seconds_bucket{le=\"" << m.taskSecondsBuckets[i] << "\"} " << m.taskSecondsCounts[i] << "\n";
  o << "tessera_task_duration_seconds_bucket{le=\"+Inf\"} " << m.taskCount << "\n"
    << "tessera_task_duration_seconds_sum " << m.taskSecondsSum << "\n"
    << "tessera_task_duration_seconds_count " << m.taskCount << "\n";
  return o.str();
}

}  // namespace tessera
