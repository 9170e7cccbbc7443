// Scenes and probes: upload (validated in full before it is stored), read,
// and delete those no live job uses.
#include "routes.h"

#include <functional>
#include <mutex>
#include <vector>

#include "http/multipart.h"
#include "http/quotas.h"
#include "route_kit.h"
#include "storage/asset_store.h"

namespace tessera {

namespace {

std::string sceneNameFor(const std::string& body) {
  return body.size() >= 4 && body.compare(0, 4, "glTF") == 0 ? "scene.glb" : "scene.gltf";
}

bool isMultipart(const Request& req) { return req.mediaType() == "multipart/form-data"; }

}  // namespace

void installAssetRoutes(Router& router, const RouteKinds& kinds, AssetStore& assets, Quotas& quotas) {
  router.add("POST", "/api/v1/scenes", kinds.upload, guarded([&assets, &quotas](const Request& req, Response& res) {
    quotas.checkStorage(req.body.size(), "this upload");
    std::vector<UploadedFile> files;
    if (isMultipart(req)) {
      for (FormPart& part : parseMultipart(req.header("content-type"), req.body)) {
        if (part.filename.empty()) continue;
        files.push_back({part.filename, std::move(part.content)});
      }
    } else {
      if (req.body.empty()) throw badRequest("empty body: send a .glb, a self-contained .gltf, or multipart/form-data");
      files.push_back({sceneNameFor(req.body), req.body});
    }
    const SceneInfo info = assets.putScene(files);
    res.setHeader("Location", "/api/v1/scenes/" + info.id);
    sendJson(res, 201, info.toJson());
  }));
  router.add("POST", "/api/v1/probes", kinds.upload, guarded([&assets, &quotas](const Request& req, Response& res) {
    quotas.checkStorage(req.body.size(), "this upload");
    std::string body;
    if (isMultipart(req)) {
      for (FormPart& part : parseMultipart(req.header("content-type"), req.body))
        if (!part.content.empty()) body = std::move(part.content);
    } else {
      body = req.body;
    }
    const ProbeInfo info = assets.putProbe(body);
    res.setHeader("Location", "/api/v1/probes/" + info.id);
    sendJson(res, 201, info.toJson());
  }));
  router.add("GET", R"(/api/v1/scenes/([^/]+))", kinds.view, guarded([&assets](const Request& req, Response& res) {
    auto info = assets.scene(req.matches[0]);
    if (!info) throw notFound("scene '" + req.matches[0] + "' does not exist");
    sendJson(res, 200, info->toJson());
  }));
  router.add("GET", R"(/api/v1/probes/([^/]+))", kinds.view, guarded([&assets](const Request& req, Response& res) {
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
  router.add("DELETE", R"(/api/v1/scenes/([^/]+))", kinds.submit,
             removeAsset("scene", "scene", [&assets](const std::string& id) { return assets.scene(id).has_value(); },
                         [&assets](const std::string& id) { return assets.removeScene(id); }));
  router.add("DELETE", R"(/api/v1/probes/([^/]+))", kinds.submit,
             removeAsset("probe", "probe", [&assets](const std::string& id) { return assets.probe(id).has_value(); },
                         [&assets](const std::string& id) { return assets.removeProbe(id); }));
  router.add("GET", R"(/api/v1/scenes/([^/]+)/data)", kinds.view, guarded([&assets](const Request& req, Response& res) {
    auto bytes = assets.sceneBytes(req.matches[0]);
    if (!bytes) throw notFound("scene '" + req.matches[0] + "' does not exist");
    const bool glb = bytes->compare(0, 4, "glTF") == 0;
    res.setContent(std::move(*bytes), glb ? "model/gltf-binary" : "model/gltf+json");
    res.rangeable = true;
  }));
  router.add("GET", R"(/api/v1/scenes/([^/]+)/files/([^/]+))", kinds.view, guarded([&assets](const Request& req, Response& res) {
    auto bytes = assets.sceneFile(req.matches[0], req.matches[1]);
    if (!bytes) throw notFound("scene '" + req.matches[0] + "' has no file '" + req.matches[1] + "'");
    res.setContent(std::move(*bytes), "application/octet-stream");
    res.rangeable = true;
  }));
  router.add("GET", R"(/api/v1/probes/([^/]+)/data)", kinds.view, guarded([&assets](const Request& req, Response& res) {
    auto bytes = assets.probeBytes(req.matches[0]);
    if (!bytes) throw notFound("probe '" + req.matches[0] + "' does not exist");
    res.setContent(std::move(*bytes), "application/octet-stream");
    res.rangeable = true;
  }));
}

}  // namespace tessera
