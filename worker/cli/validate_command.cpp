#include "validate_command.h"

#include <algorithm>
#include <cstdio>
#include <optional>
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
    FloatImage image = readImageFile(path);
    // What the server needs to refuse, at submit, a probe_intensity that no
    // worker could render: the brightest texel (times the intensity it must
    // stay a float) and the luminance integral of each mapping the probe's
    // size allows (times the intensity it must stay under the renderer's limit).
    float brightest = 0.0f;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x)
        for (int k = 0; k < 3; ++k) brightest = std::max(brightest, image.at(x, y, image.channels >= 3 ? k : 0));
    // Only a one-texel probe fits both mappings (2:1 is latlong's alone,
    // square angular's): only then is the image copied for the second one.
    std::optional<FloatImage> copy;
    if (probeMappingFits(ProbeMapping::LatLong, image.width, image.height) &&
        probeMappingFits(ProbeMapping::Angular, image.width, image.height))
      copy = image;
    const Environment env(std::move(image), EnvironmentOptions{}, path);
    nlohmann::json integrals = nlohmann::json::object();
    integrals[probeMappingName(env.mapping())] = env.integratedLuminance();
    if (copy) {
      EnvironmentOptions other;
      other.mapping = env.mapping() == ProbeMapping::LatLong ? ProbeMapping::Angular : ProbeMapping::LatLong;
      try {
        integrals[probeMappingName(*other.mapping)] = Environment(std::move(*copy), other, path).integratedLuminance();
      } catch (const InputError&) {  // too bright read that way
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
