#pragma once
// GET /metrics in the Prometheus text exposition format.
#include <string>
#include <vector>

#include "jobs/scheduler.h"
#include "queue/work_queue.h"

namespace tessera {
std::string prometheusMetrics(const SchedulerMetrics& m, const std::vector<WorkerInfo>& workers, const std::string& queue);
}
