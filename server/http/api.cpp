#include "api.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobs/job_spec.h"
#include "jobs/scheduler.h"
#include "job_owners.h"
#include "metrics.h"
#include "openapi/openapi_document.h"
#include "multipart.h"
#include "quotas.h"
#include "queue/work_queue.h"
#include "reply.h"
#include "service_error.h"
#include "storage/asset_store.h"
#include "storage/files.h"

namespace tessera {

namespace {

using json = nlohmann::json;

// Runs a handler, turning ServiceError and anything unexpected into JSON errors.
template <class F>
Handler guarded(F f) {
  return [f](const Request& req, Response& res) {
    try {
      f(req, res);
    } catch (const ServiceError& e) {
      res = Response{};
      sendError(res, e.status(), e.code(), e.what());
    } catch (const StorageError& e) {
      // Nothing of the request was kept (writes are atomic, half-made
      // uploads removed); the client may send it again once there is room.
      res = Response{};
      sendError(res, 507, "storage",
                std::string("the server's data disk refuses writes (") + std::strerror(e.error()) +
                    "): nothing of this request was stored; free space there and send it again");
    } catch (const std::exception& e) {
      res = Response{};
      sendError(res, 500, "internal", e.what());
    }
  };
}

std::string contentTypeFor(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  return "application/octet-stream";
}

// An upload of one file is a .glb by its magic, else a .gltf.
std::string sceneNameFor(const std::string& path) {
  std::string magic;
  readFileRange(path, 0, 4, magic);
  return magic == "glTF" ? "scene.glb" : "scene.gltf";
}

// A multipart upload's parts, each a file in `parts`; the body's own file
// goes at once (it would double the upload's room on disk).
std::vector<FormFile> splitUpload(const Request& req, const TempFolder& parts) {
  std::vector<FormFile> files = splitMultipartFile(req.header("content-type"), req.bodyFile->path, parts.path());
  std::remove(req.bodyFile->path.c_str());
  return files;
}

// Tells this server's event ids from those of an earlier run of it.
const std::string& serverEpoch() {
  static const std::string epoch = std::to_string(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  return epoch;
}

std::string eventId(size_t index) { return serverEpoch() + "-" + std::to_string(index); }

// The index of the first event to send for a Last-Event-ID header: after the
// one named, if this server named it, else from the start.
size_t resumeAfter(const std::string& lastEventId) {
  const std::string prefix = serverEpoch() + "-";
  if (lastEventId.size() <= prefix.size() || lastEventId.compare(0, prefix.size(), prefix) != 0) return 0;
  const std::string index = lastEventId.substr(prefix.size());
  if (index.size() > 18 || index.find_first_not_of("0123456789") != std::string::npos) return 0;
  return size_t(std::stoull(index)) + 1;
}

bool isMultipart(const Request& req) { return req.mediaType() == "multipart/form-data"; }

std::string sessionCookie(const std::string& value, int maxAgeSeconds) {
  return std::string(kSessionCookie) + "=" + value + "; HttpOnly; SameSite=Strict; Path=/; Max-Age=" +
         std::to_string(maxAgeSeconds);
}

}  // namespace

EventStreams::Fetch eventFetcher(Scheduler& scheduler) {
  return [&scheduler](const std::string& id, size_t& next, std::string& text, bool& terminal) {
    std::vector<JobEvent> events;
    if (!scheduler.events(id, next, events, terminal, std::chrono::milliseconds(0))) return false;
    for (const JobEvent& e : events)
      text += "id: " + eventId(next++) + "\nevent: " + e.type + "\ndata: " + e.data.dump() + "\n\n";
    return true;
  };
}

void installApi(Router& router, AssetStore& assets, Scheduler& scheduler, WorkQueue& queue, const JobLimits& limits,
                const ApiOptions& options, Credentials& credentials, JobOwners& owners, Quotas& quotas) {
  RouteOptions open;  // the page, /healthz, the session
  RouteOptions view;
  view.scope = Scope::View;
  RouteOptions admin;
  admin.scope = Scope::Admin;
  RouteOptions upload;
  upload.scope = Scope::Submit;
  upload.maxBodyBytes = options.maxUploadBytes;
  upload.runOn = RunOn::Uploads;
  upload.bodyFileDir = assets.uploadDir();
  upload.tooLargeMessage = "the request body is larger than the server accepts (--max-upload-mb " +
                           std::to_string(options.maxUploadBytes >> 20) + ")";
  RouteOptions submitJson;
  submitJson.scope = Scope::Submit;
  submitJson.jsonBody = true;
  submitJson.maxBodyBytes = options.maxJsonBytes;
  submitJson.tooLargeMessage = "the job description is larger than " + std::to_string(options.maxJsonBytes) + " bytes";
  RouteOptions submit;
  submit.scope = Scope::Submit;

  RouteOptions health;
  health.runOn = RunOn::Loop;
  router.add("GET", "/healthz", health, [](const Request&, Response& res) { res.setContent("ok\n", "text/plain"); });

  const auto httpMetrics = options.httpMetrics;
  router.add("GET", "/metrics", view, guarded([&scheduler, &queue, httpMetrics](const Request&, Response& res) {
    res.setContent(prometheusMetrics(scheduler.metrics(), queue.workers(), queue.name()) + queue.metricsText() +
                       (httpMetrics ? httpMetrics() : ""),
                   "text/plain; version=0.0.4");
  }));

  // ---- The page's session: a token once, then an HttpOnly cookie.
  router.add("POST", "/api/v1/session", open, guarded([&credentials](const Request& req, Response& res) {
    if (!credentials.enabled()) {
      sendJson(res, 200, {{"scope", "admin"}, {"token_required", false}});
      return;
    }
    std::string owner;
    const Scope scope = credentials.scopeOfToken(Credentials::bearerToken(req), owner);
    if (scope == Scope::None) {
      res.setHeader("WWW-Authenticate", "Bearer");
      throw ServiceError(401, "unauthorized", "missing or wrong bearer token");
    }
    res.setHeader("Set-Cookie", sessionCookie(credentials.openSession(scope, owner), Credentials::kSessionHours * 3600));
    res.setHeader("Cache-Control", "no-store");
    sendJson(res, 200, {{"scope", scopeName(scope)}, {"token_required", true}});
  }));
  router.add("GET", "/api/v1/session", open, guarded([&credentials](const Request& req, Response& res) {
    sendJson(res, 200, {{"scope", scopeName(req.scope)}, {"token_required", credentials.enabled()}});
  }));
  router.add("DELETE", "/api/v1/session", open, guarded([&credentials](const Request& req, Response& res) {
    credentials.closeSession(req);
    res.setHeader("Set-Cookie", sessionCookie("", 0));
    sendJson(res, 200, {{"scope", "none"}, {"token_required", credentials.enabled()}});
  }));

  // ---- Assets
  router.add("POST", "/api/v1/scenes", upload, guarded([&assets, &quotas](const Request& req, Response& res) {
    quotas.checkStorage(req.bodySize(), "this upload", req.bodySize());  // already in DATA/tmp
    if (req.bodySize() == 0) throw badRequest("empty body: send a .glb, a self-contained .gltf, or multipart/form-data");
    TempFolder parts(assets.uploadDir());
    std::vector<UploadedFile> files;
    if (isMultipart(req)) {
      for (const FormFile& part : splitUpload(req, parts))
        if (!part.filename.empty()) files.push_back({part.filename, part.path, part.size});
    } else {
      files.push_back({sceneNameFor(req.bodyFile->path), req.bodyFile->path, req.bodyFile->size});
    }
    const SceneInfo info = assets.putScene(files);
    res.setHeader("Location", "/api/v1/scenes/" + info.id);
    sendJson(res, 201, info.toJson());
  }));
  router.add("POST", "/api/v1/probes", upload, guarded([&assets, &quotas](const Request& req, Response& res) {
    quotas.checkStorage(req.bodySize(), "this upload", req.bodySize());  // already in DATA/tmp
    if (req.bodySize() == 0) throw badRequest("empty probe upload");
    TempFolder parts(assets.uploadDir());
    UploadedFile probe{"probe", req.bodyFile->path, req.bodyFile->size};
    if (isMultipart(req)) {
      probe = UploadedFile{};
      for (const FormFile& part : splitUpload(req, parts))
        if (part.size > 0) probe = {"probe", part.path, part.size};
    }
    const ProbeInfo info = assets.putProbe(probe);
    res.setHeader("Location", "/api/v1/probes/" + info.id);
    sendJson(res, 201, info.toJson());
  }));
  router.add("GET", R"(/api/v1/scenes/([^/]+))", view, guarded([&assets](const Request& req, Response& res) {
    auto info = assets.scene(req.matches[0]);
    if (!info) throw notFound("scene '" + req.matches[0] + "' does not exist");
    sendJson(res, 200, info->toJson());
  }));
  router.add("GET", R"(/api/v1/probes/([^/]+))", view, guarded([&assets](const Request& req, Response& res) {
    auto info = assets.probe(req.matches[0]);
    if (!info) throw notFound("probe '" + req.matches[0] + "' does not exist");
    sendJson(res, 200, info->toJson());
  }));
  // Assets have no owner (content-addressed: two users' same upload is one
  // asset); a submit token may remove any that no live job uses.
  auto removeAsset = [&quotas](const char* kind, const char* field, std::function<bool(const std::string&)> exists,
                               std::function<bool(const std::string&)> remove) {
    return guarded([&quotas, kind, field, exists, remove](const Request& req, Response& res) {
      const std::string id = req.matches[0];
      std::lock_guard<std::mutex> lock(quotas.mutex());
      if (!exists(id)) throw notFound(std::string(kind) + " '" + id + "' does not exist");
      const std::string job = quotas.liveJobUsing(field, id);
      if (!job.empty())
        throw ServiceError(409, "in_use", std::string(kind) + " '" + id + "' is used by job " + job +
                                              ", which has not ended: cancel it or wait for it first");
      if (!remove(id)) throw notFound(std::string(kind) + " '" + id + "' does not exist");
      sendJson(res, 200, {{"id", id}, {"deleted", true}});
    });
  };
  router.add("DELETE", R"(/api/v1/scenes/([^/]+))", submit,
             removeAsset("scene", "scene", [&assets](const std::string& id) { return assets.scene(id).has_value(); },
                         [&assets](const std::string& id) { return assets.removeScene(id); }));
  router.add("DELETE", R"(/api/v1/probes/([^/]+))", submit,
             removeAsset("probe", "probe", [&assets](const std::string& id) { return assets.probe(id).has_value(); },
                         [&assets](const std::string& id) { return assets.removeProbe(id); }));
  router.add("GET", R"(/api/v1/scenes/([^/]+)/data)", view, guarded([&assets](const Request& req, Response& res) {
    auto path = assets.scenePath(req.matches[0]);
    if (!path) throw notFound("scene '" + req.matches[0] + "' does not exist");
    std::string magic;
    readFileRange(*path, 0, 4, magic);
    res.setFile(*path, magic == "glTF" ? "model/gltf-binary" : "model/gltf+json");
    res.rangeable = true;
  }));
  router.add("GET", R"(/api/v1/scenes/([^/]+)/files/([^/]+))", view, guarded([&assets](const Request& req, Response& res) {
    auto path = assets.sceneFilePath(req.matches[0], req.matches[1]);
    if (!path) throw notFound("scene '" + req.matches[0] + "' has no file '" + req.matches[1] + "'");
    res.setFile(*path, "application/octet-stream");
    res.rangeable = true;
  }));
  router.add("GET", R"(/api/v1/probes/([^/]+)/data)", view, guarded([&assets](const Request& req, Response& res) {
    auto path = assets.probePath(req.matches[0]);
    if (!path) throw notFound("probe '" + req.matches[0] + "' does not exist");
    res.setFile(*path, "application/octet-stream");
    res.rangeable = true;
  }));

  // ---- Jobs
  router.add("POST", "/api/v1/jobs", submitJson, guarded([&assets, &scheduler, &limits, &owners, &quotas](const Request& req, Response& res) {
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
    // Its checkpoint (the film: 52 bytes a pixel) and final EXR (16 a pixel).
    quotas.checkStorage(uint64_t(spec.width) * uint64_t(spec.height) * 68, "this job");
    const std::string id = scheduler.submit(spec);
    owners.set(id, req.owner);
    res.setHeader("Location", "/api/v1/jobs/" + id);
    sendJson(res, 201, *scheduler.status(id));
  }));
  router.add("GET", "/api/v1/jobs", view, guarded([&scheduler](const Request&, Response& res) {
    sendJson(res, 200, {{"jobs", scheduler.list()}});
  }));
  router.add("GET", R"(/api/v1/jobs/([^/]+))", view, guarded([&scheduler](const Request& req, Response& res) {
    auto status = scheduler.status(req.matches[0]);
    if (!status) throw notFound("job '" + req.matches[0] + "' does not exist");
    sendJson(res, 200, *status);
  }));
  router.add("DELETE", R"(/api/v1/jobs/([^/]+))", submit, guarded([&scheduler, &owners](const Request& req, Response& res) {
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
    sendJson(res, 200, *scheduler.status(id));
  }));
  router.add("GET", R"(/api/v1/jobs/([^/]+)/image\.png)", view, guarded([&scheduler](const Request& req, Response& res) {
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
  router.add("GET", R"(/api/v1/jobs/([^/]+)/image\.exr)", view, guarded([&scheduler](const Request& req, Response& res) {
    auto exr = scheduler.imageExr(req.matches[0]);
    if (!exr) throw notFound("job '" + req.matches[0] + "' does not exist");
    res.setHeader("Cache-Control", "no-store");
    res.setContent(std::move(*exr), "image/x-exr");
    res.rangeable = true;
  }));
  router.add("GET", R"(/api/v1/jobs/([^/]+)/events)", view, guarded([&scheduler](const Request& req, Response& res) {
    const std::string id = req.matches[0];
    if (!scheduler.status(id)) throw notFound("job '" + id + "' does not exist");
    // Event ids are "<this server's start>-<index>": a browser that lost the
    // connection sends the last one back as Last-Event-ID and resumes after
    // it; an id from before a restart (whose server numbered another list)
    // starts over.
    const size_t first = resumeAfter(req.header("last-event-id"));
    std::vector<JobEvent> pending;
    bool terminal = false;
    if (first > 0 && scheduler.events(id, first, pending, terminal, std::chrono::milliseconds(0)) && terminal &&
        pending.empty()) {
      res.status = 204;  // after an ended job's last event: nothing will come, and an EventSource stops
      return;
    }
    res.setHeader("Cache-Control", "no-store");
    res.stream = EventStreamStart{id, first};
  }));

  // The OpenAPI document of this API (docs/openapi.yaml, embedded at build time).
  router.add("GET", "/api/v1/openapi.json", view, [](const Request&, Response& res) {
    res.setContent(std::string(openApiDocument()), "application/json");
  });

  router.add("GET", "/api/v1/workers", admin, guarded([&queue](const Request&, Response& res) {
    json list = json::array();
    for (const WorkerInfo& w : queue.workers())
      list.push_back({{"id", w.id}, {"host", w.host}, {"pid", w.pid}, {"threads", w.threads}, {"alive", w.alive},
                      {"seconds_since_heartbeat", w.secondsSinceHeartbeat}, {"busy_task", w.busyTask},
                      {"tasks_done", w.tasksDone}, {"tasks_held", w.tasksHeld}, {"restarts", w.restarts}});
    json answer = {{"queue", queue.name()}, {"workers", list}};
    // What a farm worker started with only --server joins (tessera-worker asks here).
    if (!queue.url().empty()) answer["queue_url"] = queue.url();
    sendJson(res, 200, answer);
  }));

  // ---- The page
  const std::string webDir = options.webDir;
  router.add("GET", R"(/([A-Za-z0-9_.-]*))", open, [webDir](const Request& req, Response& res) {
    std::string name = req.matches[0];
    if (name.empty()) name = "index.html";
    std::string bytes;
    if (!isSafeFileName(name) || !readFile(webDir + "/" + name, bytes)) {
      sendError(res, 404, "not_found", "no such page: /" + name);
      return;
    }
    res.setContent(std::move(bytes), contentTypeFor(name));
    res.rangeable = true;
  });
}

}  // namespace tessera
