// Jobs: submit, list, status, cancel (and purge), and their images.
#include "routes.h"

#include <cmath>
#include <cstdlib>
#include <mutex>

#include "http/job_owners.h"
#include "http/json_views.h"
#include "http/quotas.h"
#include "jobs/job_spec.h"
#include "jobs/scheduler.h"
#include "route_kit.h"
#include "storage/asset_store.h"

namespace tessera {

void installJobRoutes(Router& router, const RouteKinds& kinds, AssetStore& assets, Scheduler& scheduler,
                      const JobLimits& limits, JobOwners& owners, Quotas& quotas) {
  router.add("POST", "/api/v1/jobs", kinds.submitJson, guarded([&assets, &scheduler, &limits, &owners, &quotas](const Request& req, Response& res) {
    if (req.body.empty()) throw badRequest("a job needs a body: a JSON job description (CONTRACT \"REST API\")");
    json body;
    try {
      body = json::parse(req.body);
    } catch (const json::exception& e) {  // parse errors, and numbers past double's range (1e400)
      throw badRequest(std::string("the body is not valid JSON: ") + e.what());
    }
    std::lock_guard<std::mutex> lock(quotas.mutex());
    quotas.checkQueued(req.owner);
    const JobSpec spec = JobSpec::parse(body, limits, assets);
    // Its checkpoint (the film: 52 bytes a pixel) and final EXR (16 a pixel);
    // a target-error job's checkpoint also has the rendered sums (24), and its
    // EXR, like a time-limited job's, the samples (4).
    const uint64_t bytesPerPixel = spec.targetError > 0 ? 96 : spec.timeLimitSeconds > 0 ? 72 : 68;
    quotas.checkStorage(uint64_t(spec.width) * uint64_t(spec.height) * bytesPerPixel, "this job");
    const std::string id = scheduler.submit(spec);
    owners.set(id, req.owner);
    res.setHeader("Location", "/api/v1/jobs/" + id);
    sendJson(res, 201, toJson(*scheduler.status(id)));
  }));
  router.add("GET", "/api/v1/jobs", kinds.view, guarded([&scheduler](const Request&, Response& res) {
    json jobs = json::array();
    for (const JobStatus& status : scheduler.list()) jobs.push_back(toJson(status));
    sendJson(res, 200, {{"jobs", jobs}});
  }));
  router.add("GET", R"(/api/v1/jobs/([^/]+))", kinds.view, guarded([&scheduler](const Request& req, Response& res) {
    auto status = scheduler.status(req.matches[0]);
    if (!status) throw notFound("job '" + req.matches[0] + "' does not exist");
    sendJson(res, 200, toJson(*status));
  }));
  router.add("DELETE", R"(/api/v1/jobs/([^/]+))", kinds.submit, guarded([&scheduler, &owners](const Request& req, Response& res) {
    const std::string id = req.matches[0];
    if (!scheduler.status(id)) throw notFound("job '" + id + "' does not exist");
    if (req.scope < Scope::Admin && owners.owner(id) != req.owner)
      throw ServiceError(403, "forbidden", "job '" + id + "' was submitted with another token: only it or an admin token may cancel it");
    if (!scheduler.cancel(id)) throw notFound("job '" + id + "' does not exist");
    const std::string purge = req.param("purge");
    if (req.hasParam("purge") && purge != "0" && purge != "false") {
      // Canceled above if it had not ended: its files go now, and the job with them.
      if (scheduler.purge(id) == Scheduler::PurgeResult::NotFound) throw notFound("job '" + id + "' does not exist");
      sendJson(res, 200, {{"id", id}, {"purged", true}});
      return;
    }
    sendJson(res, 200, toJson(*scheduler.status(id)));
  }));
  router.add("GET", R"(/api/v1/jobs/([^/]+)/image\.png)", kinds.view, guarded([&scheduler](const Request& req, Response& res) {
    float exposure = 0.0f;
    if (req.hasParam("exposure")) {
      const std::string v = req.param("exposure");
      char* end = nullptr;
      // Range-checked before rounding to float: 64.00000000000001 is past 64.
      const double stops = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(stops) || std::abs(stops) > 64)
        throw badRequest("exposure must be a number of stops between -64 and 64");
      exposure = float(stops);
    }
    auto png = scheduler.previewPng(req.matches[0], exposure);
    if (!png) throw notFound("job '" + req.matches[0] + "' does not exist");
    res.setHeader("Cache-Control", "no-store");
    res.setContent(std::string(png->begin(), png->end()), "image/png");
  }));
  router.add("GET", R"(/api/v1/jobs/([^/]+)/samples\.png)", kinds.view, guarded([&scheduler](const Request& req, Response& res) {
    auto png = scheduler.samplesPng(req.matches[0]);
    if (!png) throw notFound("job '" + req.matches[0] + "' does not exist");
    res.setHeader("Cache-Control", "no-store");
    res.setContent(std::string(png->begin(), png->end()), "image/png");
  }));
  router.add("GET", R"(/api/v1/jobs/([^/]+)/image\.exr)", kinds.view, guarded([&scheduler](const Request& req, Response& res) {
    auto exr = scheduler.imageExr(req.matches[0]);
    if (!exr) throw notFound("job '" + req.matches[0] + "' does not exist");
    res.setHeader("Cache-Control", "no-store");
    res.setContent(std::move(*exr), "image/x-exr");
    res.rangeable = true;
  }));
}

}  // namespace tessera
