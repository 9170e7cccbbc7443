// The Scene's Embree half: the BVH that commit() builds and the ray queries
// on it. Apart from scene.cpp so that a scene can be committed without it
// (Scene::Tracing::None: tessera-validate, which links no Embree).
#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "embree_device.h"
#include "errors.h"
#include "ray_recording.h"
#include "scene.h"
#include "scene_builder.h"

namespace tessera {

thread_local RayRecording* detail::currentRayRecording = nullptr;

__attribute__((noinline)) void detail::appendRay(RayRecording& r, std::vector<RecordedRay> RayRecording::*kind,
                                                 const vec3& o, const vec3& d, float tMax) {
  if ((r.*kind).size() < r.limit) (r.*kind).push_back({o, d, tMax});
}

void Scene::commit() {
  commitGeometry();
  buildTracing();
  lights_.build(*this);
}

// Here rather than in scene_builder.cpp: a binary that builds scenes to
// trace them links Embree, one that only reads them (buildWithoutTracing) does not.
std::unique_ptr<Scene> SceneBuilder::build() {
  std::unique_ptr<Scene> scene = finish();
  scene->commit();
  return scene;
}

void Scene::buildTracing() {
  releaseTracing_ = [](Scene& s) {
    if (s.rtcScene_) rtcReleaseScene(s.rtcScene_);
    if (s.device_) rtcReleaseDevice(s.device_);
  };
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

}  // namespace tessera
