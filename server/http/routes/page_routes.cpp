// The page: static files of web/ for GET /NAME.
#include "routes.h"

#include <filesystem>

#include "route_kit.h"

namespace tessera {

namespace {

std::string contentTypeFor(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  return "application/octet-stream";
}

}  // namespace

void installPageRoutes(Router& router, const RouteKinds& kinds, const ApiOptions& options) {
  const std::string webDir = options.webDir;
  router.add("GET", R"(/([A-Za-z0-9_.-]*))", kinds.open, [webDir](const Request& req, Response& res) {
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
