#pragma once
// Bounds-checked reading of glTF accessors: every byte an accessor names must
// lie inside its buffer view and buffer, or the file is rejected.
#include <tiny_gltf.h>

#include <string>
#include <vector>
#include "math.h"

namespace tessera {

// Each reader throws InputError(source, ...) on a malformed accessor.
std::vector<vec3> readVec3Accessor(const tinygltf::Model& model, int accessor, const std::string& source);
std::vector<vec2> readVec2Accessor(const tinygltf::Model& model, int accessor, const std::string& source);
std::vector<uint32_t> readIndexAccessor(const tinygltf::Model& model, int accessor, const std::string& source);

}  // namespace tessera
