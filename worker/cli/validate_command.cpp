#include "validate_command.h"

#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "arguments.h"
#include "render/environment.h"
#include "render/errors.h"
#include "render/gltf_loader.h"
#include "render/scene_builder.h"

namespace tessera {

int runValidateCommand(int argc, char** argv) {
  const Arguments args(argc, argv, 2, {}, {});
  if (args.positional().size() != 2 || (args.positional()[0] != "scene" && args.positional()[0] != "probe"))
    throw InputError("command line", "usage: tessera-worker validate scene|probe FILE");
  const std::string& kind = args.positional()[0];
  const std::string& path = args.positional()[1];
  nlohmann::json out;
  if (kind == "scene") {
    SceneBuilder builder;
    GltfLoadOptions options;
    options.sandboxExternalFiles = true;
    loadGltfFile(path, builder, options);
    const std::unique_ptr<Scene> scene = builder.build();
    out = {{"triangles", scene->triangles.size()},
           {"emitters", scene->emissiveTriangleCount() + scene->punctualLights.size()},
           {"cameras", scene->cameraCount},
           {"warnings", scene->warnings}};
  } else {
    const Environment env = Environment::load(path, EnvironmentOptions{});
    out = {{"width", env.width()}, {"height", env.height()}, {"mapping", probeMappingName(env.mapping())}};
  }
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

}  // namespace tessera
