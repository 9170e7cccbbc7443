#include "scene.h"

#include <algorithm>
#include <cstring>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "pbr_mapping.h"
#include "errors.h"
#include "ray_recording.h"

namespace tessera {

Scene::Scene() = default;

// Through a pointer that buildTracing sets: a scene committed without
// tracing (tessera-validate) references no Embree symbol.
Scene::~Scene() {
  if (releaseTracing_) releaseTracing_(*this);
}

void Scene::commitGeometry() {
  if (committed_) throw std::logic_error("Scene::commit called twice");
  committed_ = true;

  lo_ = vec3(std::numeric_limits<float>::max());
  hi_ = vec3(-std::numeric_limits<float>::max());
  // Over the vertices of triangles only: the vertices of dropped triangles
  // (non-finite, or too far out) stay in the vertex array.
  bool any = false;
  auto include = [&](const vec3& p) {
    lo_ = glm::min(lo_, p);
    hi_ = glm::max(hi_, p);
    any = true;
  };
  for (const Triangle& t : triangles)
    for (uint32_t v : t.v) include(positions[v]);
  for (const PunctualLight& l : punctualLights)
    if (l.type != PunctualType::Directional) include(l.position);
  if (!any) lo_ = hi_ = vec3(0.0f);

  for (Material& m : materials) {
    const auto detailed = [](const TextureRef& r) { return r.used() && (r.transformed || r.texCoord != 0); };
    m.surfaceDetail = m.metallicRoughnessTexture.used() || m.normalTexture.used() || !colors.empty() ||
                      detailed(m.baseColorTexture) || detailed(m.emissionTexture);
  }
  triangleNormals_.resize(triangles.size());
  triangleAreas_.resize(triangles.size());
  flatShading_.resize(triangles.size());
  for (size_t i = 0; i < triangles.size(); ++i) {
    const Triangle& t = triangles[i];
    const vec3 &p0 = positions[t.v[0]], &p1 = positions[t.v[1]], &p2 = positions[t.v[2]];
    const vec3 cross = glm::cross(p1 - p0, p2 - p0);
    const float len = glm::length(cross);
    const bool ok = len > 0.0f && std::isfinite(len);
    triangleNormals_[i] = ok ? cross / len : vec3(0.0f);
    triangleAreas_[i] = ok ? 0.5f * len : 0.0f;
    const vec3 &n0 = normals[t.v[0]], &n1 = normals[t.v[1]], &n2 = normals[t.v[2]];
    flatShading_[i] = n0 == n1 && n1 == n2 && std::abs(glm::dot(n0, n0) - 1.0f) < 1e-6f;
  }

}

void Scene::commitWithoutTracing() {
  commitGeometry();
  lights_.build(*this);
}

size_t Scene::emissiveTriangleCount() const {
  size_t n = 0;
  for (const Triangle& t : triangles)
    if (materials[t.material].isEmissive()) ++n;
  return n;
}

Camera Scene::cameraFor(int width, int height) const {
  if (camera) return *camera;
  return Camera::framing(lo_, hi_, float(width) / float(height));
}


vec2 Scene::insideTriangle(float b1, float b2) {
  constexpr float kInset = 1e-5f;
  if (b1 >= kInset && b2 >= kInset && 1.0f - b1 - b2 >= kInset) return vec2(b1, b2);  // the usual case
  const float b0 = std::max(1.0f - b1 - b2, kInset);
  b1 = std::max(b1, kInset);
  b2 = std::max(b2, kInset);
  const float sum = b0 + b1 + b2;
  return vec2(b1 / sum, b2 / sum);
}

// Inlined into both callers: out of line, the call cost 1% of a render's instructions.
__attribute__((always_inline)) inline void Scene::fillPointGeometry(uint32_t tri, float b1, float b2,
                                                                    SurfacePoint& sp) const {
  const Triangle& t = triangles[tri];
  const float b0 = 1.0f - b1 - b2;
  sp.triangle = tri;
  sp.material = &materials[t.material];
  sp.p = b0 * positions[t.v[0]] + b1 * positions[t.v[1]] + b2 * positions[t.v[2]];
  sp.ng = triangleNormals_[tri];
  sp.uv = b0 * uvs[t.v[0]] + b1 * uvs[t.v[1]] + b2 * uvs[t.v[2]];
  // Only for materials that read the optional attributes: the two stores
  // cost the seed's materials 0.7% of a Cornell box's instructions (callgrind).
  if (sp.material->surfaceDetail) [[unlikely]] sp.barycentric = vec2(b1, b2);
}

void Scene::fillSurfacePoint(uint32_t tri, float b1, float b2, SurfacePoint& sp) const {
  fillPointGeometry(tri, b1, b2, sp);
  const Triangle& t = triangles[tri];
  if (flatShading_[tri]) {
    sp.ns = normals[t.v[0]];
  } else {
    const float b0 = 1.0f - b1 - b2;
    const vec3 n = b0 * normals[t.v[0]] + b1 * normals[t.v[1]] + b2 * normals[t.v[2]];
    const float nlen2 = glm::dot(n, n);
    sp.ns = nlen2 > 1e-24f && std::isfinite(nlen2) ? n * (1.0f / std::sqrt(nlen2)) : sp.ng;
  }
  // (No tangents anywhere: the loader said the map cannot be applied.)
  if (sp.material->surfaceDetail && sp.material->normalTexture.used() && !tangents.empty())
    sp.ns = normalMapped(sp, sp.ns);
  // Interpolated normals on the back of the triangle are mis-authored: the
  // winding is what defines the emitting side, so the shading normal follows it.
  if (glm::dot(sp.ns, sp.ng) < 0.0f) sp.ns = -sp.ns;
}

__attribute__((noinline)) vec3 Scene::normalMapped(const SurfacePoint& sp, const vec3& ns) const {
  const Triangle& t = triangles[sp.triangle];
  const float b1 = sp.barycentric.x, b2 = sp.barycentric.y, b0 = 1.0f - b1 - b2;
  const vec4 tw = b0 * tangents[t.v[0]] + b1 * tangents[t.v[1]] + b2 * tangents[t.v[2]];
  // Gram-Schmidt against the interpolated normal; bitangent = cross(N, T) * w (glTF).
  vec3 tangent = vec3(tw) - glm::dot(vec3(tw), ns) * ns;
  const float len2 = glm::dot(tangent, tangent);
  if (!(len2 > 1e-20f) || !std::isfinite(len2)) return ns;  // no usable tangent here
  tangent *= 1.0f / std::sqrt(len2);
  const vec3 bitangent = glm::cross(ns, tangent) * (tw.w < 0.0f ? -1.0f : 1.0f);
  const Material& m = *sp.material;
  const Color c = textures[size_t(m.normalTexture.index)].lookup(textureCoordinates(m.normalTexture, sp));
  const vec3 local((2.0f * c.r - 1.0f) * m.normalScale, (2.0f * c.g - 1.0f) * m.normalScale, 2.0f * c.b - 1.0f);
  const vec3 n = local.x * tangent + local.y * bitangent + local.z * ns;
  const float n2 = glm::dot(n, n);
  return n2 > 1e-20f && std::isfinite(n2) ? n * (1.0f / std::sqrt(n2)) : ns;
}

__attribute__((noinline)) vec2 Scene::textureCoordinates(const TextureRef& ref, const SurfacePoint& sp) const {
  vec2 uv = sp.uv;
  if (ref.texCoord == 1 && !uvs1.empty()) {
    const Triangle& t = triangles[sp.triangle];
    const float b1 = sp.barycentric.x, b2 = sp.barycentric.y, b0 = 1.0f - b1 - b2;
    uv = b0 * uvs1[t.v[0]] + b1 * uvs1[t.v[1]] + b2 * uvs1[t.v[2]];
  }
  return ref.apply(uv);
}

vec4 Scene::vertexColor(const SurfacePoint& sp) const {
  if (colors.empty()) return vec4(1.0f);
  const Triangle& t = triangles[sp.triangle];
  const float b1 = sp.barycentric.x, b2 = sp.barycentric.y, b0 = 1.0f - b1 - b2;
  return b0 * colors[t.v[0]] + b1 * colors[t.v[1]] + b2 * colors[t.v[2]];
}

float Scene::alphaAt(uint32_t tri, vec2 b) const {
  const Material& m = materials[triangles[tri].material];
  if (!m.hasCoverage()) return 1.0f;
  SurfacePoint sp;
  fillPointGeometry(tri, b.x, b.y, sp);
  sp.barycentric = b;
  float a = m.alpha * vertexColor(sp).a;
  if (m.baseColorTexture.used()) a *= textures[size_t(m.baseColorTexture.index)].alpha(textureCoordinates(m.baseColorTexture, sp));
  return a;
}

float Scene::coverage(uint32_t tri, vec2 b) const {
  const Material& m = materials[triangles[tri].material];
  if (!m.hasCoverage()) return 1.0f;
  const float a = alphaAt(tri, b);
  return m.alphaMode == AlphaMode::Mask ? (a >= m.alphaCutoff ? 1.0f : 0.0f) : a;
}

SurfacePoint Scene::emitterPoint(uint32_t tri, float b1, float b2) const {
  SurfacePoint sp;
  fillPointGeometry(tri, b1, b2, sp);
  sp.barycentric = vec2(b1, b2);
  sp.ns = sp.ng;
  return sp;
}

PhongBrdf Scene::brdfAt(const SurfacePoint& sp) const {
  const Material& m = *sp.material;
  // The seed's materials (constant, or a base colour texture on TEXCOORD_0)
  // take the short path; whatever else a glTF material asks for, the long one.
  if (m.surfaceDetail) return detailedBrdfAt(sp);
  PhongBrdf brdf;
  Color base(1.0f);
  if (m.baseColorTexture.used()) base = textures[size_t(m.baseColorTexture.index)].lookup(sp.uv);
  brdf.kd = m.kdFactor * base;
  brdf.ks = m.ksConstant + m.ksTint * base;
  brdf.exponent = m.exponent;
  return brdf;
}

__attribute__((noinline)) PhongBrdf Scene::detailedBrdfAt(const SurfacePoint& sp) const {
  const Material& m = *sp.material;
  PhongBrdf brdf;
  Color base(1.0f);
  if (m.baseColorTexture.used())
    base = textures[size_t(m.baseColorTexture.index)].lookup(textureCoordinates(m.baseColorTexture, sp));
  if (!colors.empty()) base *= vec3(vertexColor(sp));
  if (m.metallicRoughnessTexture.used()) {
    // Metallic and roughness vary per hit: the glTF -> Phong mapping is made here.
    const Color mr =
        textures[size_t(m.metallicRoughnessTexture.index)].lookup(textureCoordinates(m.metallicRoughnessTexture, sp));
    return phongFromMetallicRoughness(m.pbr.baseColor * base, m.pbr.metallic * mr.b, m.pbr.roughness * mr.g);
  }
  brdf.kd = m.kdFactor * base;
  brdf.ks = m.ksConstant + m.ksTint * base;
  brdf.exponent = m.exponent;
  return brdf;
}

GlassBsdf Scene::glassAt(const SurfacePoint& sp, bool outside) const {
  const Material& m = *sp.material;
  GlassBsdf g;
  g.phong = brdfAt(sp);
  Color base(1.0f);
  if (m.baseColorTexture.used())
    base = textures[size_t(m.baseColorTexture.index)].lookup(textureCoordinates(m.baseColorTexture, sp));
  if (!colors.empty()) base *= vec3(vertexColor(sp));
  float roughness = m.glassRoughness, weight = m.transmission;
  if (m.metallicRoughnessTexture.used()) {
    // As brdfAt: metallic and roughness per hit, and metal covers the dielectric base.
    const Color mr =
        textures[size_t(m.metallicRoughnessTexture.index)].lookup(textureCoordinates(m.metallicRoughnessTexture, sp));
    roughness = std::clamp(m.pbr.roughness * mr.g, 0.0f, 1.0f);
    weight = m.transmissionFactor * (1.0f - std::clamp(m.pbr.metallic * mr.b, 0.0f, 1.0f));
  }
  g.dielectric.eta = m.thinWalled || outside ? m.ior : 1.0f / m.ior;
  g.dielectric.alpha = roughness * roughness;
  g.dielectric.thin = m.thinWalled;
  g.dielectric.tint = m.transmissionTint * base;
  g.weight = std::min(weight, 1.0f);
  return g;
}

Color Scene::emissionAt(const SurfacePoint& sp) const {
  const Material& m = *sp.material;
  Color e = m.emission;
  if (m.emissionTexture.used()) e *= textures[size_t(m.emissionTexture.index)].lookup(textureCoordinates(m.emissionTexture, sp));
  return e;
}

Color Scene::emittedTowards(const SurfacePoint& sp, const vec3& w) const {
  const Material& m = *sp.material;
  if (!m.isEmissive()) return Color(0.0f);
  if (!m.doubleSided && glm::dot(sp.ng, w) <= 0.0f) return Color(0.0f);
  return emissionAt(sp);
}

}  // namespace tessera
