#include "asset_statistics.h"

#include <algorithm>
#include <cstdio>
#include <new>
#include <optional>
#include <string>

#include "cli/arguments.h"
#include "render/environment.h"
#include "render/errors.h"
#include "render/gltf_loader.h"
#include "render/image_io.h"
#include "render/scene_builder.h"

namespace tessera {

nlohmann::json assetStatistics(const std::string& kind, const std::string& path) {
  nlohmann::json out;
  if (kind == "scene") {
    SceneBuilder builder;
    GltfLoadOptions options;
    options.sandboxExternalFiles = true;
    loadGltfFile(path, builder, options);
    // No BVH: these numbers do not need one, and tessera-validate links no Embree.
    const std::unique_ptr<Scene> scene = builder.buildWithoutTracing();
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
  return out;
}

int runValidate(int argc, char** argv, int firstPositional, const std::string& usage) {
  const Arguments args(argc, argv, firstPositional, {}, {});
  if (args.positional().size() != 2 || (args.positional()[0] != "scene" && args.positional()[0] != "probe"))
    throw InputError("command line", usage);
  std::printf("%s\n", assetStatistics(args.positional()[0], args.positional()[1]).dump().c_str());
  return 0;
}

int reportFailure(const char* program) {
  try {
    throw;
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return 2;
  } catch (const ConfigurationError& e) {
    std::fprintf(stderr, "%s: configuration error: %s\n", program, e.what());
    return kExitInstallationError;
  } catch (const InstallationError& e) {
    std::fprintf(stderr, "%s: broken installation: %s\n", program, e.what());
    return kExitInstallationError;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr,
                 "%s: out of memory: the scene or the image is too large for this machine "
                 "(or for the process's memory limit)\n", program);
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", program, e.what());
    return 1;
  } catch (...) {  // not a std::exception: still an answer, not an abort
    std::fprintf(stderr, "%s: internal error: an unknown exception\n", program);
    return 1;
  }
}

}  // namespace tessera
