#include "scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "embree_device.h"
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
  // Interpolated normals on the back of the triangle are mis-authored: the
  // winding is what defines the emitting side, so the shading normal follows it.
  if (glm::dot(sp.ns, sp.ng) < 0.0f) sp.ns = -sp.ns;
}

SurfacePoint Scene::emitterPoint(uint32_t tri, float b1, float b2) const {
  SurfacePoint sp;
  fillPointGeometry(tri, b1, b2, sp);
  sp.ns = sp.ng;
  return sp;
}

PhongBrdf Scene::brdfAt(const SurfacePoint& sp) const {
  const Material& m = *sp.material;
  PhongBrdf brdf;
  Color base(1.0f);
  if (m.baseColorTexture >= 0) base = textures[size_t(m.baseColorTexture)].lookup(sp.uv);
  brdf.kd = m.kdFactor * base;
  brdf.ks = m.ksConstant + m.ksTint * base;
  brdf.exponent = m.exponent;
  return brdf;
}

GlassBsdf Scene::glassAt(const SurfacePoint& sp, bool outside) const {
  const Material& m = *sp.material;
  GlassBsdf g;
  Color base(1.0f);
  if (m.baseColorTexture >= 0) base = textures[size_t(m.baseColorTexture)].lookup(sp.uv);
  g.phong.kd = m.kdFactor * base;
  g.phong.ks = m.ksConstant + m.ksTint * base;
  g.phong.exponent = m.exponent;
  g.dielectric.eta = m.thinWalled || outside ? m.ior : 1.0f / m.ior;
  g.dielectric.alpha = m.glassRoughness * m.glassRoughness;
  g.dielectric.thin = m.thinWalled;
  g.dielectric.tint = m.transmissionTint * base;
  g.weight = std::min(m.transmission, 1.0f);
  return g;
}

Color Scene::emissionAt(const SurfacePoint& sp) const {
  const Material& m = *sp.material;
  Color e = m.emission;
  if (m.emissionTexture >= 0) e *= textures[size_t(m.emissionTexture)].lookup(sp.uv);
  return e;
}

Color Scene::emittedTowards(const SurfacePoint& sp, const vec3& w) const {
  const Material& m = *sp.material;
  if (!m.isEmissive()) return Color(0.0f);
  if (!m.doubleSided && glm::dot(sp.ng, w) <= 0.0f) return Color(0.0f);
  return emissionAt(sp);
}

}  // namespace tessera
