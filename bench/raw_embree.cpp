#include "raw_embree.h"

#include "render/embree_device.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <stdexcept>

namespace bench {

namespace {

// Rays per task: large enough that scheduling costs nothing next to traversal.
constexpr uint64_t kGrain = 4096;

// Traces rays [0, count) of `pool` (cyclically) on `threads` threads, timed.
// traceRange(context, first, end, poolIndex) traces rays first..end-1, the
// first being pool[poolIndex], and returns how many hit or were blocked.
template <typename TraceRange>
TraceResult timedTrace(const std::vector<CompactRay>& pool, uint64_t count, int threads, TraceRange traceRange) {
  TraceResult result;
  result.rays = count;
  if (pool.empty() || count == 0) return result;
  std::atomic<uint64_t> hits{0};
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  const double cpuStart = processCpuSeconds();
  const auto start = std::chrono::steady_clock::now();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<uint64_t>(0, count, kGrain), [&](const tbb::blocked_range<uint64_t>& r) {
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);  // RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT, as in Scene
      hits.fetch_add(traceRange(context, r.begin(), r.end(), r.begin() % pool.size()), std::memory_order_relaxed);
    });
  });
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.cpuSeconds = processCpuSeconds() - cpuStart;
  result.hits = hits.load();
  return result;
}

// One ray per call: perRay(context, ray) says whether it hit or was blocked.
template <typename PerRay>
TraceResult traceAll(const std::vector<CompactRay>& pool, uint64_t count, int threads, PerRay perRay) {
  return timedTrace(pool, count, threads, [&](RTCIntersectContext& context, uint64_t first, uint64_t end, uint64_t i) {
    uint64_t local = 0;
    for (uint64_t n = first; n < end; ++n) {
      local += perRay(context, pool[i]) ? 1 : 0;
      if (++i == pool.size()) i = 0;
    }
    return local;
  });
}

RTCRay8& rayOf(RTCRayHit8& p) { return p.ray; }
RTCRay8& rayOf(RTCRay8& p) { return p; }

// Packets of eight consecutive pool rays, as Scene::intersectPacket and
// occludedPacket trace a wave's rays: the ceiling of the packet path.
// perPacket(valid, context, packet) returns the valid lanes that hit or were blocked.
template <typename Packet, typename PerPacket>
TraceResult tracePackets8(const std::vector<CompactRay>& pool, uint64_t count, int threads, PerPacket perPacket) {
  return timedTrace(pool, count, threads, [&](RTCIntersectContext& context, uint64_t first, uint64_t end, uint64_t i) {
    uint64_t local = 0;
    for (uint64_t n = first; n < end; n += 8) {
      alignas(32) Packet packet;
      alignas(32) int valid[8];
      RTCRay8& ray = rayOf(packet);
      for (int k = 0; k < 8; ++k) {
        const CompactRay& cr = pool[i];
        valid[k] = n + k < end ? -1 : 0;
        ray.org_x[k] = cr.org[0];
        ray.org_y[k] = cr.org[1];
        ray.org_z[k] = cr.org[2];
        ray.dir_x[k] = cr.dir[0];
        ray.dir_y[k] = cr.dir[1];
        ray.dir_z[k] = cr.dir[2];
        ray.tnear[k] = 0.0f;
        ray.tfar[k] = cr.tfar;
        ray.mask[k] = 0xffffffffu;
        ray.flags[k] = 0;
        ray.time[k] = 0.0f;
        if (++i == pool.size()) i = 0;
      }
      local += perPacket(valid, context, packet);
    }
    return local;
  });
}

}  // namespace

RawEmbreeScene::RawEmbreeScene(const std::vector<float>& positions, const std::vector<uint32_t>& indices) {
  device_ = rtcNewDevice(tessera::embreeKernels().config.c_str());  // Scene's kernels
  if (!device_) throw std::runtime_error("raw Embree: cannot create a device");
  scene_ = rtcNewScene(device_);
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  if (!indices.empty()) {
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), positions.size() / 3));
    for (size_t i = 0; i < positions.size(); ++i) vb[i] = positions[i];
    auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(uint32_t), indices.size() / 3));
    for (size_t i = 0; i < indices.size(); ++i) ib[i] = indices[i];
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(scene_);
}

RawEmbreeScene::~RawEmbreeScene() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

TraceResult RawEmbreeScene::intersect(const std::vector<CompactRay>& pool, uint64_t count, int threads) const {
  RTCScene scene = scene_;
  return traceAll(pool, count, threads, [scene](RTCIntersectContext& context, const CompactRay& cr) {
    RTCRayHit rh;
    rh.ray.org_x = cr.org[0];
    rh.ray.org_y = cr.org[1];
    rh.ray.org_z = cr.org[2];
    rh.ray.dir_x = cr.dir[0];
    rh.ray.dir_y = cr.dir[1];
    rh.ray.dir_z = cr.dir[2];
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = cr.tfar;
    rh.ray.mask = 0xffffffffu;
    rh.ray.flags = 0;
    rh.ray.time = 0.0f;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &rh);
    return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  });
}

TraceResult RawEmbreeScene::occluded(const std::vector<CompactRay>& pool, uint64_t count, int threads) const {
  RTCScene scene = scene_;
  return traceAll(pool, count, threads, [scene](RTCIntersectContext& context, const CompactRay& cr) {
    RTCRay ray;
    ray.org_x = cr.org[0];
    ray.org_y = cr.org[1];
    ray.org_z = cr.org[2];
    ray.dir_x = cr.dir[0];
    ray.dir_y = cr.dir[1];
    ray.dir_z = cr.dir[2];
    ray.tnear = 0.0f;
    ray.tfar = cr.tfar;
    ray.mask = 0xffffffffu;
    ray.flags = 0;
    ray.time = 0.0f;
    rtcOccluded1(scene, &context, &ray);
    return ray.tfar < 0.0f;  // Embree sets tfar = -inf when the segment is blocked
  });
}


TraceResult RawEmbreeScene::intersect8(const std::vector<CompactRay>& pool, uint64_t count, int threads) const {
  RTCScene scene = scene_;
  return tracePackets8<RTCRayHit8>(pool, count, threads, [scene](const int* valid, RTCIntersectContext& context,
                                                                 RTCRayHit8& p) {
    for (int k = 0; k < 8; ++k) {
      p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      p.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect8(valid, scene, &context, &p);
    uint64_t hits = 0;
    for (int k = 0; k < 8; ++k) hits += valid[k] && p.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    return hits;
  });
}

TraceResult RawEmbreeScene::occluded8(const std::vector<CompactRay>& pool, uint64_t count, int threads) const {
  RTCScene scene = scene_;
  return tracePackets8<RTCRay8>(pool, count, threads, [scene](const int* valid, RTCIntersectContext& context,
                                                              RTCRay8& p) {
    rtcOccluded8(valid, scene, &context, &p);
    uint64_t blocked = 0;
    for (int k = 0; k < 8; ++k) blocked += valid[k] && p.tfar[k] < 0.0f;
    return blocked;
  });
}

}  // namespace bench
