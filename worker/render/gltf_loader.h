#pragma once
// glTF 2.0 (.glb, .gltf with external or data-URI buffers) -> SceneBuilder.
// Follows CONTRACT "Scene conventions": node hierarchy and transforms,
// indexed triangle meshes (normals fall back to geometric), the first camera
// of the default scene, materials per gltf_material.h, baseColor and emissive
// textures through OpenImageIO, KHR_lights_punctual. Whatever is ignored comes
// back as a warning in Scene::warnings.
#include <optional>
#include <string>
#include <vector>
#include "scene_builder.h"

namespace tessera {

// How KHR_lights_punctual intensities are read. The extension says candela
// (point, spot) and lux (directional), photometric units; emission is
// radiometric. Photometric ones become radiometric at 683 lm/W, as Blender's
// importer does by default (683 lux = 1 W/m^2, 683 cd = 1 W/sr). `Watts`
// reads them as W/sr and W/m^2, for files written that way.
enum class LightUnits { Photometric, Watts };
constexpr float kLumensPerWatt = 683.0f;
std::optional<LightUnits> parseLightUnits(const std::string& name);

struct GltfLoadOptions {
  LightUnits lightUnits = LightUnits::Photometric;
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
