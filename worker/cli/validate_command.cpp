#include "validate_command.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "arguments.h"
#include "render/environment.h"
#include "render/errors.h"
#include "render/gltf_loader.h"
#include "render/image_io.h"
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
    const FloatImage image = readImageFile(path);
    const Environment env(image, EnvironmentOptions{}, path);
    // What the server needs to refuse, at submit, a probe_intensity that no
    // worker could render: the brightest texel (times the intensity it must
    // stay a float) and the luminance integral of each mapping the probe's
    // size allows (times the intensity it must stay under the renderer's limit).
    float brightest = 0.0f;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x)
        for (int k = 0; k < 3; ++k) brightest = std::max(brightest, image.at(x, y, image.channels >= 3 ? k : 0));
    nlohmann::json integrals = nlohmann::json::object();
    for (const ProbeMapping mapping : {ProbeMapping::LatLong, ProbeMapping::Angular}) {
      if (mapping == env.mapping()) {
        integrals[probeMappingName(mapping)] = env.integratedLuminance();
        continue;
      }
      EnvironmentOptions other;
      other.mapping = mapping;
      try {
        integrals[probeMappingName(mapping)] = Environment(image, other, path).integratedLuminance();
      } catch (const InputError&) {  // a mapping this size cannot take
      }
    }
    out = {{"width", env.width()},
           {"height", env.height()},
           {"mapping", probeMappingName(env.mapping())},
           {"brightest_texel", brightest},
           {"luminance_integral", integrals}};
  }
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

}  // namespace tessera
