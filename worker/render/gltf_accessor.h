#pragma once
// Bounds-checked reading of glTF accessors: every byte an accessor names must
// lie inside its buffer view and buffer, or the file is rejected. Sparse
// accessors (core glTF 2.0) are read as the spec says: the base values (zeros
// without a bufferView), then the listed elements replaced.
#include <tiny_gltf.h>

#include <string>
#include <vector>
#include "math.h"

namespace tessera {

// Each reader throws InputError(source, ...) on a malformed accessor.
std::vector<vec3> readVec3Accessor(const tinygltf::Model& model, int accessor, const std::string& source);
std::vector<vec2> readVec2Accessor(const tinygltf::Model& model, int accessor, const std::string& source);
std::vector<vec4> readVec4Accessor(const tinygltf::Model& model, int accessor, const std::string& source);
// COLOR_0: VEC3 (alpha 1) or VEC4, float or normalised unsigned integers.
std::vector<vec4> readColorAccessor(const tinygltf::Model& model, int accessor, const std::string& source);
std::vector<uint32_t> readIndexAccessor(const tinygltf::Model& model, int accessor, const std::string& source);

}  // namespace tessera
