#pragma once
// The one mapping between a RenderTask message and the render core's
// settings, used by the worker (to render) and the server (to make tasks).
#include <string>

#include "render/environment.h"
#include "render/gltf_loader.h"
#include "render/render.h"
#include "tessera.pb.h"

namespace tessera {

// Throws InputError("task", ...) for unknown names.
RenderSettings settingsFromTask(const proto::RenderTask& task);
EnvironmentOptions environmentOptionsFromTask(const proto::RenderTask& task);
// Whether the task's environment builds the MIS-compensated table (part of
// what a cached scene is keyed by).
bool misCompensationFromTask(const proto::RenderTask& task);
GltfLoadOptions gltfOptionsFromTask(const proto::RenderTask& task);
TileRect rectFromTask(const proto::RenderTask& task);

// Where assets live under a data directory: DIR/scenes/<id>/<file_name>.
std::string assetPath(const std::string& dataDir, const proto::AssetRef& ref);

}  // namespace tessera
