#pragma once
// Per-vertex tangents for normal mapping where a mesh has none, the
// MikkTSpace way in its essentials (what glTF asks for): per triangle the
// tangent and bitangent that carry the texture's (u, up) axes onto the
// surface, summed at each vertex weighted by the triangle's angle there,
// then made orthogonal to the vertex normal; w = +-1 says whether
// cross(N, T) points along the summed bitangent. glTF's v runs down the
// image while tangent space's +Y is up the image, hence the sign of dv.
// MikkTSpace also splits vertices whose triangles disagree in handedness;
// this keeps them whole (their w follows the majority of the angle).
#include <cstdint>
#include <vector>
#include "math.h"

namespace tessera {

// `normals` may be empty (then the triangles' own normals are summed).
// A vertex with no usable uv gradient gets tangent (0, 0, 0, 1): no bending there.
std::vector<vec4> generateTangents(const std::vector<vec3>& positions, const std::vector<vec3>& normals,
                                   const std::vector<vec2>& uvs, const std::vector<uint32_t>& indices);

}  // namespace tessera
