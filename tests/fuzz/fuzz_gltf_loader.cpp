// The validator's scene path (worker/validate/asset_statistics.cpp: the loader
// with the sandbox on, then the scene built) on one .glb or .gltf upload
// from memory. No folder: a URI that names a file is refused, as for an
// upload that brought no other files; data: URIs and embedded images are read.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/errors.h"
#include "render/gltf_loader.h"
#include "render/scene_builder.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<unsigned char> bytes(data, data + size);
  tessera::GltfLoadOptions options;
  options.sandboxExternalFiles = true;
  try {
    tessera::SceneBuilder builder;
    tessera::loadGltfMemory(bytes, "", "fuzz.glb", builder, options);
    builder.buildWithoutTracing();  // as tessera-validate builds it
  } catch (const tessera::InputError&) {
    // The loader's contract: a bad file is an InputError, nothing else.
  }
  return 0;
}
