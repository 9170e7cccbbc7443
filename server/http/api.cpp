#include "api.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <regex>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobs/job_spec.h"
#include "jobs/scheduler.h"
#include "metrics.h"
#include "openapi/openapi_document.h"
#include "queue/work_queue.h"
#include "service_error.h"
#include "storage/asset_store.h"
#include "storage/files.h"

namespace tessera {

namespace {

using json = nlohmann::json;
using httplib::Request;
using httplib::Response;

void sendJson(Response& res, int status, const json& body) {
  res.status = status;
  // Messages may quote client bytes (a file name, a parse error's "last read"):
  // invalid UTF-8 becomes U+FFFD instead of a throw that turns a 4xx into a 500.
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

void sendError(Response& res, int status, const std::string& code, const std::string& message) {
  sendJson(res, status, {{"error", {{"code", code}, {"message", message}}}});
}

// Runs a handler, turning ServiceError and anything unexpected into JSON errors.
template <class F>
httplib::Server::Handler guarded(F f) {
  return [f](const Request& req, Response& res) {
    try {
      f(req, res);
    } catch (const ServiceError& e) {
      sendError(res, e.status(), e.code(), e.what());
    } catch (const StorageError& e) {
      // Nothing of the request was kept (writes are atomic, half-made
      // uploads removed); the client may send it again once there is room.
      sendError(res, 507, "storage",
                std::string("the server's data disk refuses writes (") + std::strerror(e.error()) +
                    "): nothing of this request was stored; free space there and send it again");
    } catch (const std::exception& e) {
      sendError(res, 500, "internal", e.what());
    }
  };
}

bool constantTimeEquals(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= (unsigned char)(a[i] ^ b[i]);
  return diff == 0;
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

std::string sceneNameFor(const std::string& body) {
  return body.size() >= 4 && body.compare(0, 4, "glTF") == 0 ? "scene.glb" : "scene.gltf";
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

}  // namespace

void installApi(httplib::Server& server, AssetStore& assets, Scheduler& scheduler, WorkQueue& queue,
                const JobLimits& limits, const ApiOptions& options, std::atomic<bool>& stopping) {
  server.set_payload_max_length(options.maxUploadBytes);

  // Authentication: with a token, every API call and /metrics needs it.
  server.set_pre_routing_handler([options](const Request& req, Response& res) {
    if (options.token.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const bool protectedPath = req.path.rfind("/api/", 0) == 0 || req.path == "/metrics";
    if (!protectedPath) return httplib::Server::HandlerResponse::Unhandled;
    const std::string header = req.get_header_value("Authorization");
    std::string given = header.rfind("Bearer ", 0) == 0 ? header.substr(7) : "";
    if (given.empty() && req.has_param("token")) given = req.get_param_value("token");  // EventSource cannot set headers
    if (!constantTimeEquals(given, options.token)) {
      sendError(res, 401, "unauthorized", "missing or wrong bearer token");
      res.set_header("WWW-Authenticate", "Bearer");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });

  // Every route is registered through `route`, which also keeps its pattern
  // and method for the error handler's 405s.
  struct Route {
    std::regex pattern;
    std::string method;
  };
  auto routes = std::make_shared<std::vector<Route>>();
  auto route = [&server, routes](const std::string& method, const std::string& pattern,
                                 httplib::Server::Handler handler) {
    routes->push_back({std::regex(pattern), method});
    if (method == "GET") server.Get(pattern, std::move(handler));
    else if (method == "POST") server.Post(pattern, std::move(handler));
    else server.Delete(pattern, std::move(handler));
  };
  server.set_error_handler([routes](const Request& req, Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 413)
      sendError(res, 413, "too_large",
                req.get_header_value("Content-Type").rfind("application/x-www-form-urlencoded", 0) == 0
                    ? "form-encoded bodies are limited to 8 KiB: send files as application/octet-stream or multipart/form-data"
                    : "the request body is larger than the server accepts (--max-upload-mb)");
    else if (res.status == 404 || res.status == 400) {
      // A path a route matches, asked with another method, is a 405 naming
      // the methods it takes; also when the library refused the request
      // first (a POST without a body is a 400 before any route sees it).
      std::string allowed;
      bool methodAllowed = false;
      for (const char* method : {"GET", "POST", "DELETE"})
        for (const Route& r : *routes)
          if (r.method == method && std::regex_match(req.path, r.pattern)) {
            allowed += (allowed.empty() ? "" : ", ") + std::string(method);
            methodAllowed = methodAllowed || req.method == method;
            break;
          }
      if (!allowed.empty() && !methodAllowed) {
        res.set_header("Allow", allowed);
        sendError(res, 405, "method_not_allowed", req.method + " " + req.path + ": allowed are " + allowed);
      } else if (res.status == 404) {
        sendError(res, 404, "not_found", "no such endpoint: " + req.method + " " + req.path);
      } else {
        const bool bodyless = req.method == "POST" && !req.has_header("Content-Length") && !req.has_header("Transfer-Encoding");
        sendError(res, 400, "bad_request",
                  "malformed request to " + req.method + " " + req.path +
                      (bodyless ? " (a POST needs a body with Content-Length)" : ""));
      }
    }
    else sendError(res, res.status, "error", "HTTP error " + std::to_string(res.status));
  });

  route("GET", "/healthz", [](const Request&, Response& res) { res.set_content("ok\n", "text/plain"); });

  route("GET", "/metrics", guarded([&scheduler, &queue](const Request&, Response& res) {
    res.set_content(prometheusMetrics(scheduler.metrics(), queue.workers(), queue.name()) + queue.metricsText(),
                    "text/plain; version=0.0.4");
  }));

  // ---- Assets
  route("POST", "/api/v1/scenes", guarded([&assets](const Request& req, Response& res) {
    std::vector<UploadedFile> files;
    if (req.is_multipart_form_data()) {
      for (const auto& [field, part] : req.files) {
        if (part.filename.empty()) continue;
        files.push_back({part.filename, part.content});
      }
    } else {
      if (req.body.empty()) throw badRequest("empty body: send a .glb, a self-contained .gltf, or multipart/form-data");
      files.push_back({sceneNameFor(req.body), req.body});
    }
    const SceneInfo info = assets.putScene(files);
    res.set_header("Location", "/api/v1/scenes/" + info.id);
    sendJson(res, 201, info.toJson());
  }));
  route("POST", "/api/v1/probes", guarded([&assets](const Request& req, Response& res) {
    std::string body = req.body;
    if (req.is_multipart_form_data()) {
      body.clear();
      for (const auto& [field, part] : req.files)
        if (!part.content.empty()) body = part.content;
    }
    const ProbeInfo info = assets.putProbe(body);
    res.set_header("Location", "/api/v1/probes/" + info.id);
    sendJson(res, 201, info.toJson());
  }));
  route("GET", R"(/api/v1/scenes/([^/]+))", guarded([&assets](const Request& req, Response& res) {
    auto info = assets.scene(req.matches[1]);
    if (!info) throw notFound("scene '" + std::string(req.matches[1]) + "' does not exist");
    sendJson(res, 200, info->toJson());
  }));
  route("GET", R"(/api/v1/probes/([^/]+))", guarded([&assets](const Request& req, Response& res) {
    auto info = assets.probe(req.matches[1]);
    if (!info) throw notFound("probe '" + std::string(req.matches[1]) + "' does not exist");
    sendJson(res, 200, info->toJson());
  }));
  route("GET", R"(/api/v1/scenes/([^/]+)/data)", guarded([&assets](const Request& req, Response& res) {
    auto bytes = assets.sceneBytes(req.matches[1]);
    if (!bytes) throw notFound("scene '" + std::string(req.matches[1]) + "' does not exist");
    res.set_content(*bytes, bytes->compare(0, 4, "glTF") == 0 ? "model/gltf-binary" : "model/gltf+json");
  }));
  route("GET", R"(/api/v1/scenes/([^/]+)/files/([^/]+))", guarded([&assets](const Request& req, Response& res) {
    auto bytes = assets.sceneFile(req.matches[1], req.matches[2]);
    if (!bytes) throw notFound("scene '" + std::string(req.matches[1]) + "' has no file '" + std::string(req.matches[2]) + "'");
    res.set_content(*bytes, "application/octet-stream");
  }));
  route("GET", R"(/api/v1/probes/([^/]+)/data)", guarded([&assets](const Request& req, Response& res) {
    auto bytes = assets.probeBytes(req.matches[1]);
    if (!bytes) throw notFound("probe '" + std::string(req.matches[1]) + "' does not exist");
    res.set_content(*bytes, "application/octet-stream");
  }));

  // ---- Jobs
  route("POST", "/api/v1/jobs", guarded([&assets, &scheduler, &limits, options](const Request& req, Response& res) {
    if (req.body.size() > options.maxJsonBytes)
      throw tooLarge("the job description is larger than " + std::to_string(options.maxJsonBytes) + " bytes");
    json body;
    try {
      body = json::parse(req.body);
    } catch (const json::exception& e) {  // parse errors, and numbers past double's range (1e400)
      throw badRequest(std::string("the body is not valid JSON: ") + e.what());
    }
    const JobSpec spec = JobSpec::parse(body, limits, assets);
    const std::string id = scheduler.submit(spec);
    res.set_header("Location", "/api/v1/jobs/" + id);
    sendJson(res, 201, *scheduler.status(id));
  }));
  route("GET", "/api/v1/jobs", guarded([&scheduler](const Request&, Response& res) {
    sendJson(res, 200, {{"jobs", scheduler.list()}});
  }));
  route("GET", R"(/api/v1/jobs/([^/]+))", guarded([&scheduler](const Request& req, Response& res) {
    auto status = scheduler.status(req.matches[1]);
    if (!status) throw notFound("job '" + std::string(req.matches[1]) + "' does not exist");
    sendJson(res, 200, *status);
  }));
  route("DELETE", R"(/api/v1/jobs/([^/]+))", guarded([&scheduler](const Request& req, Response& res) {
    const std::string id = req.matches[1];
    if (!scheduler.cancel(id)) throw notFound("job '" + id + "' does not exist");
    sendJson(res, 200, *scheduler.status(id));
  }));
  route("GET", R"(/api/v1/jobs/([^/]+)/image\.png)", guarded([&scheduler](const Request& req, Response& res) {
    float exposure = 0.0f;
    if (req.has_param("exposure")) {
      const std::string v = req.get_param_value("exposure");
      char* end = nullptr;
      exposure = std::strtof(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(exposure) || std::abs(exposure) > 64)
        throw badRequest("exposure must be a number of stops between -64 and 64");
    }
    auto png = scheduler.previewPng(req.matches[1], exposure);
    if (!png) throw notFound("job '" + std::string(req.matches[1]) + "' does not exist");
    res.set_header("Cache-Control", "no-store");
    res.set_content(std::string(png->begin(), png->end()), "image/png");
  }));
  route("GET", R"(/api/v1/jobs/([^/]+)/image\.exr)", guarded([&scheduler](const Request& req, Response& res) {
    auto exr = scheduler.imageExr(req.matches[1]);
    if (!exr) throw notFound("job '" + std::string(req.matches[1]) + "' does not exist");
    res.set_header("Cache-Control", "no-store");
    res.set_content(*exr, "image/x-exr");
  }));
  auto openStreams = std::make_shared<std::atomic<int>>(0);
  const int maxStreams = options.maxEventStreams;
  route("GET", R"(/api/v1/jobs/([^/]+)/events)", guarded([&scheduler, &stopping, openStreams, maxStreams](
                                                             const Request& req, Response& res) {
    const std::string id = req.matches[1];
    if (!scheduler.status(id)) throw notFound("job '" + id + "' does not exist");
    // Event ids are "<this server's start>-<index>": a browser that lost the
    // connection sends the last one back as Last-Event-ID and resumes after
    // it; an id from before a restart (whose server numbered another list)
    // starts over.
    const size_t first = resumeAfter(req.get_header_value("Last-Event-ID"));
    std::vector<JobEvent> pending;
    bool terminal = false;
    if (first > 0 && scheduler.events(id, first, pending, terminal, std::chrono::milliseconds(0)) && terminal &&
        pending.empty()) {
      res.status = 204;  // after an ended job's last event: nothing will come, and an EventSource stops
      return;
    }
    if (openStreams->fetch_add(1) >= maxStreams) {
      openStreams->fetch_sub(1);
      res.set_header("Retry-After", "5");
      throw unavailable(std::to_string(maxStreams) + " event streams are open already; close one, or poll GET /api/v1/jobs/" + id);
    }
    auto next = std::make_shared<size_t>(first);
    res.set_header("Cache-Control", "no-store");
    res.set_chunked_content_provider("text/event-stream", [&scheduler, &stopping, id, next](size_t, httplib::DataSink& sink) {
      while (!stopping) {
        std::vector<JobEvent> events;
        bool terminal = false;
        if (!scheduler.events(id, *next, events, terminal, std::chrono::milliseconds(1000))) return false;
        std::string chunk;
        for (const JobEvent& e : events) {
          chunk += "id: " + eventId((*next)++) + "\nevent: " + e.type + "\ndata: " + e.data.dump() + "\n\n";
        }
        if (chunk.empty()) chunk = ": keep-alive\n\n";
        if (!sink.is_writable() || !sink.write(chunk.data(), chunk.size())) return false;
        if (terminal) {
          sink.done();
          return true;
        }
      }
      return false;
    }, [openStreams](bool) { openStreams->fetch_sub(1); });  // however the stream ended
  }));

  // The OpenAPI document of this API (docs/openapi.yaml, embedded at build time).
  route("GET", "/api/v1/openapi.json", [](const Request&, Response& res) {
    res.set_content(std::string(openApiDocument()), "application/json");
  });

  route("GET", "/api/v1/workers", guarded([&queue](const Request&, Response& res) {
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
  route("GET", R"(/([A-Za-z0-9_.-]*))", [webDir](const Request& req, Response& res) {
    std::string name = req.matches[1];
    if (name.empty()) name = "index.html";
    std::string bytes;
    if (!isSafeFileName(name) || !readFile(webDir + "/" + name, bytes)) {
      sendError(res, 404, "not_found", "no such page: /" + name);
      return;
    }
    res.set_content(bytes, contentTypeFor(name));
  });
}

}  // namespace tessera
