#pragma once
// The JSON the API answers with, made from the plain structs of the layers
// below (docs/openapi.yaml names every field: keep them in step).
#include <nlohmann/json.hpp>

#include "jobs/job_event.h"
#include "jobs/job_status.h"
#include "queue/work_queue.h"

namespace tessera {

// The job resource: its spec's fields and its progress.
nlohmann::json toJson(const JobStatus& status);
nlohmann::json toJson(const WorkerInfo& worker);
// An event's data: the fields its type carries.
nlohmann::json toJson(const JobEvent& event);

}  // namespace tessera
