#pragma once
// glTF 2.0 (.glb, .gltf with external or data-URI buffers) -> SceneBuilder.
// Follows CONTRACT "Scene conventions": node hierarchy and transforms,
// indexed triangle meshes (normals fall back to geometric), the first camera
// of the default scene, materials per gltf_material.h, baseColor and emissive
// textures through OpenImageIO, KHR_lights_punctual. Whatever is ignored comes
// back as a warning in Scene::warnings.
#include <string>
#include <vector>
#include "scene_builder.h"

namespace tessera {

struct GltfLoadOptions {
  // Files a .gltf names must lie inside its own folder (no "..", no absolute
  // paths, no links out). The server always sets this; the CLI does too by default.
  bool sandboxExternalFiles = true;
  size_t maxExternalFileBytes = size_t(1) << 30;
};

// Throws InputError naming `path` for truncated, corrupt or inconsistent files.
void loadGltfFile(const std::string& path, SceneBuilder& builder, const GltfLoadOptions& options = {});

// The same from memory: `baseDir` resolves external URIs (empty: none allowed).
void loadGltfMemory(const std::vector<unsigned char>& bytes, const std::string& baseDir, const std::string& source,
                    SceneBuilder& builder, const GltfLoadOptions& options = {});

}  // namespace tessera
