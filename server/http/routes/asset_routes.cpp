// Scenes and probes: upload (validated in full before it is stored), read,
// and delete those no live job uses.
#include "routes.h"

#include <cstdio>
#include <functional>
#include <mutex>
#include <vector>

#include "http/multipart.h"
#include "http/quotas.h"
#include "route_kit.h"
#include "storage/asset_store.h"

namespace tessera {

namespace {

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

bool isMultipart(const Request& req) { return req.mediaType() == "multipart/form-data"; }

}  // namespace

void installAssetRoutes(Router& router, const RouteKinds& kinds, AssetStore& assets, Quotas& quotas) {
  router.add("POST", "/api/v1/scenes", kinds.upload, guarded([&assets, &quotas](const Request& req, Response& res) {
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
  router.add("POST", "/api/v1/probes", kinds.upload, guarded([&assets, &quotas](const Request& req, Response& res) {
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
    auto path = assets.scenePath(req.matches[0]);
    if (!path) throw notFound("scene '" + req.matches[0] + "' does not exist");
    std::string magic;
    readFileRange(*path, 0, 4, magic);
    res.setFile(*path, magic == "glTF" ? "model/gltf-binary" : "model/gltf+json");
    res.rangeable = true;
  }));
  router.add("GET", R"(/api/v1/scenes/([^/]+)/files/([^/]+))", kinds.view, guarded([&assets](const Request& req, Response& res) {
    auto path = assets.sceneFilePath(req.matches[0], req.matches[1]);
    if (!path) throw notFound("scene '" + req.matches[0] + "' has no file '" + req.matches[1] + "'");
    res.setFile(*path, "application/octet-stream");
    res.rangeable = true;
  }));
  router.add("GET", R"(/api/v1/probes/([^/]+)/data)", kinds.view, guarded([&assets](const Request& req, Response& res) {
    auto path = assets.probePath(req.matches[0]);
    if (!path) throw notFound("probe '" + req.matches[0] + "' does not exist");
    res.setFile(*path, "application/octet-stream");
    res.rangeable = true;
  }));
}

}  // namespace tessera
