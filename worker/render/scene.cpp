#include "scene.h"

#include <algorithm>
#include <cstring>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "embree_device.h"
#include "pbr_mapping.h"
#include "errors.h"
#include "ray_recording.h"

namespace tessera {

thread_local RayRecording* detail::currentRayRecording = nullptr;

__attribute__((noinline)) void detail::appendRay(RayRecording& r, std::vector<RecordedRay> RayRecording::*kind,
                                                 const vec3& o, const vec3& d, float tMax) {
  if ((r.*kind).size() < r.limit) (r.*kind).push_back({o, d, tMax});
}

Scene::Scene() = default;

Scene::~Scene() {
  if (rtcScene_) rtcReleaseScene(rtcScene_);
  if (device_) rtcReleaseDevice(device_);
}

void Scene::commit() {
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

  const EmbreeKernels kernels = embreeKernels();
  device_ = rtcNewDevice(kernels.config.c_str());
  if (!device_) {
    if (rtcGetDeviceError(nullptr) == RTC_ERROR_UNSUPPORTED_CPU)
      throw ConfigurationError("Embree refuses its " + kernels.isa + " kernels on this CPU (TESSERA_EMBREE_ISA)");
    throw std::runtime_error("Embree: cannot create a device");
  }
  rtcScene_ = rtcNewScene(device_);
  // Robust traversal: no missed hits along shared edges, so no light leaks
  // through the cracks between touching triangles.
  rtcSetSceneFlags(rtcScene_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(rtcScene_, RTC_BUILD_QUALITY_HIGH);
  if (!triangles.empty()) {
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), positions.size()));
    for (size_t i = 0; i < positions.size(); ++i) {
      vb[3 * i + 0] = positions[i].x;
      vb[3 * i + 1] = positions[i].y;
      vb[3 * i + 2] = positions[i].z;
    }
    auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(uint32_t), triangles.size()));
    for (size_t i = 0; i < triangles.size(); ++i)
      for (int k = 0; k < 3; ++k) ib[3 * i + k] = triangles[i].v[k];
    hasCoverage_ = std::any_of(materials.begin(), materials.end(), [](const Material& m) { return m.hasCoverage(); });
    if (hasCoverage_) {
      // Shadow rays see through cut-outs too: the same filter for both queries.
      rtcSetGeometryUserData(geom, this);
      rtcSetGeometryIntersectFilterFunction(geom, &Scene::coverageFilter);
      rtcSetGeometryOccludedFilterFunction(geom, &Scene::coverageFilter);
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(rtcScene_, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(rtcScene_);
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

bool Scene::intersect(const vec3& o, const vec3& d, float tMax, SurfacePoint& hit, RayCounters& c) const {
  ++c.intersect;
  recordRay(&RayRecording::intersect, o, d, tMax);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = o.x;
  rh.ray.org_y = o.y;
  rh.ray.org_z = o.z;
  rh.ray.dir_x = d.x;
  rh.ray.dir_y = d.y;
  rh.ray.dir_z = d.z;
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = tMax;
  rh.ray.mask = 0xffffffffu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(rtcScene_, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  makeHit(rh.hit.primID, rh.hit.u, rh.hit.v, d, hit);
  return true;
}

void Scene::makeHit(uint32_t tri, float u, float v, const vec3& d, SurfacePoint& hit) const {
  const vec2 b = insideTriangle(u, v);
  fillSurfacePoint(tri, b.x, b.y, hit);
  if (!(glm::dot(hit.ng, hit.ng) > 0.0f)) {
    // A sliver whose normal underflowed: face the ray.
    hit.ng = hit.ns = -d;
  }
}

namespace {

// Lanes [0, count) valid, the rest left out of the traversal.
template <typename Packet>
void fillPacket(Packet& ray, int valid[Scene::kPacketSize], const Scene::Segment* rays, int count) {
  for (int k = 0; k < Scene::kPacketSize; ++k) {
    valid[k] = k < count ? -1 : 0;
    const Scene::Segment& r = rays[k < count ? k : 0];
    ray.org_x[k] = r.origin.x;
    ray.org_y[k] = r.origin.y;
    ray.org_z[k] = r.origin.z;
    ray.dir_x[k] = r.direction.x;
    ray.dir_y[k] = r.direction.y;
    ray.dir_z[k] = r.direction.z;
    ray.tnear[k] = 0.0f;
    ray.tfar[k] = r.tMax;
    ray.mask[k] = 0xffffffffu;
    ray.flags[k] = 0;
    ray.time[k] = 0.0f;
  }
}

// Counts and records a packet's rays, as the one-ray calls do one by one.
void countAndRecord(uint64_t& counter, std::vector<RecordedRay> RayRecording::*kind, const Scene::Segment* rays,
                    int count) {
  counter += uint64_t(count);
  for (int k = 0; k < count; ++k) recordRay(kind, rays[k].origin, rays[k].direction, rays[k].tMax);
}

}  // namespace

void Scene::intersectPacket(const Segment* rays, int count, SurfacePoint* hits, bool* found, RayCounters& c) const {
  countAndRecord(c.intersect, &RayRecording::intersect, rays, count);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  alignas(32) RTCRayHit8 rh;
  alignas(32) int valid[kPacketSize];
  fillPacket(rh.ray, valid, rays, count);
  for (int k = 0; k < kPacketSize; ++k) {
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect8(valid, rtcScene_, &context, &rh);
  for (int k = 0; k < count; ++k) {
    found[k] = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    if (found[k]) makeHit(rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k], rays[k].direction, hits[k]);
  }
}

void Scene::occludedPacket(const Segment* rays, int count, bool* blocked, RayCounters& c) const {
  countAndRecord(c.occluded, &RayRecording::occluded, rays, count);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  alignas(32) RTCRay8 ray;
  alignas(32) int valid[kPacketSize];
  fillPacket(ray, valid, rays, count);
  rtcOccluded8(valid, rtcScene_, &context, &ray);
  for (int k = 0; k < count; ++k) blocked[k] = ray.tfar[k] < 0.0f;  // Embree sets tfar = -inf on a hit
}

bool Scene::occluded(const vec3& o, const vec3& d, float tMax, RayCounters& c) const {
  ++c.occluded;
  recordRay(&RayRecording::occluded, o, d, tMax);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = o.x;
  ray.org_y = o.y;
  ray.org_z = o.z;
  ray.dir_x = d.x;
  ray.dir_y = d.y;
  ray.dir_z = d.z;
  ray.tnear = 0.0f;
  ray.tfar = tMax;
  ray.mask = 0xffffffffu;
  ray.flags = 0;
  ray.time = 0.0f;
  rtcOccluded1(rtcScene_, &context, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar = -inf on a hit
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

namespace {

// A uniform number in [0, 1) from the bits of a ray and the primitive it
// meets: stochastic transparency that is the same for the same ray however
// it is traced (one ray or a packet, any thread), so images stay bit-identical.
float coverageHash(float ox, float oy, float oz, float dx, float dy, float dz, uint32_t prim) {
  uint64_t h = 0x9E3779B97F4A7C15ull ^ prim;
  for (float f : {ox, oy, oz, dx, dy, dz}) {
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    h ^= bits;
    // splitmix64's finaliser: every input bit reaches every output bit.
    h += 0x9E3779B97F4A7C15ull;
    h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
    h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
    h ^= h >> 31;
  }
  return float(h >> 40) * 0x1p-24f;
}

}  // namespace

void Scene::coverageFilter(const RTCFilterFunctionNArguments* args) {
  const Scene& scene = *static_cast<const Scene*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const uint32_t prim = RTCHitN_primID(args->hit, args->N, i);
    const Material& m = scene.materials[scene.triangles[prim].material];
    if (!m.hasCoverage()) continue;
    const float a = scene.alphaAt(prim, vec2(RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i)));
    bool pass;
    if (m.alphaMode == AlphaMode::Mask) {
      pass = !(a >= m.alphaCutoff);
    } else {
      RTCRayN* r = args->ray;
      const unsigned N = args->N;
      pass = coverageHash(RTCRayN_org_x(r, N, i), RTCRayN_org_y(r, N, i), RTCRayN_org_z(r, N, i),
                          RTCRayN_dir_x(r, N, i), RTCRayN_dir_y(r, N, i), RTCRayN_dir_z(r, N, i), prim) >= a;
    }
    if (pass) args->valid[i] = 0;  // not a hit: traversal goes on behind it
  }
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
