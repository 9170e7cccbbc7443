// Rays aimed exactly at the vertices and edges a closed mesh's triangles
// share must hit it: a ray that slips through a crack between two triangles
// is a light leak ("no light leaks through touching geometry"). This is what
// Scene's RTC_SCENE_FLAG_ROBUST buys, for 15-20% of render time. The
// renderer traces in packets of eight (Scene::intersectPacket), so the same
// rays go through both kinds of call, and there too, where neighbours tie,
// the two must pick the same triangle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "render/scene_builder.h"

namespace tessera {
namespace {

struct Aim {
  const char* what;
  std::vector<vec3> points;
  double allowedMisses;  // fraction of the rays
};

// Every vertex, every edge midpoint and every edge's 1/3 point of the
// scene's triangles: where neighbours meet.
std::vector<Aim> sharedFeatures(const Scene& scene) {
  Aim vertices{"vertices", {}, 0.005}, midpoints{"edge midpoints", {}, 0.0}, thirds{"edge thirds", {}, 0.0};
  for (const Triangle& t : scene.triangles)
    for (int e = 0; e < 3; ++e) {
      const vec3 a = scene.positions[t.v[e]], b = scene.positions[t.v[(e + 1) % 3]];
      vertices.points.push_back(a);
      midpoints.points.push_back(0.5f * (a + b));
      thirds.points.push_back(a + (b - a) / 3.0f);
    }
  return {vertices, midpoints, thirds};
}

// Edges must never let a ray through. Vertices are stricter still (a ray
// aimed exactly at a point where 4-6 triangles meet): Embree's robust mode
// lets about 0.2-0.35% of those through, its default mode 20% of those and
// 5-7% of the edge rays (measured on the sphere below), so a vertex bound of
// 0.5% holds with RTC_SCENE_FLAG_ROBUST and fails without it.
void expectEveryRayHits(const Scene& scene, const vec3& eye, const char* shape) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  RayCounters rays;
  for (const Aim& aim : sharedFeatures(scene)) {
    size_t misses = 0, packetMisses = 0, disagreements = 0;
    for (size_t first = 0; first < aim.points.size(); first += Scene::kPacketSize) {
      const int n = int(std::min<size_t>(Scene::kPacketSize, aim.points.size() - first));
      Scene::Segment packet[Scene::kPacketSize];
      for (int k = 0; k < n; ++k) packet[k] = {eye, glm::normalize(aim.points[first + k] - eye), kInf};
      // The renderer traces in packets (path_wave.h); the one-ray calls must agree with them.
      SurfacePoint packetHits[Scene::kPacketSize];
      bool found[Scene::kPacketSize], blocked[Scene::kPacketSize];
      scene.intersectPacket(packet, n, packetHits, found, rays);
      scene.occludedPacket(packet, n, blocked, rays);
      for (int k = 0; k < n; ++k) {
        SurfacePoint hit;
        const bool oneFound = scene.intersect(eye, packet[k].direction, kInf, hit, rays);
        if (!oneFound) ++misses;
        if (!scene.occluded(eye, packet[k].direction, kInf, rays)) ++misses;
        if (!found[k]) ++packetMisses;
        if (!blocked[k]) ++packetMisses;
        if (found[k] != oneFound || (oneFound && (hit.triangle != packetHits[k].triangle || hit.p != packetHits[k].p)))
          ++disagreements;
      }
    }
    const size_t allowed = size_t(aim.allowedMisses * double(2 * aim.points.size()));  // two rays per point
    EXPECT_LE(misses, allowed) << shape << ": " << misses << " of " << 2 * aim.points.size()
                               << " rays aimed at its " << aim.what << " went through it";
    EXPECT_LE(packetMisses, allowed) << shape << ": " << packetMisses << " of " << 2 * aim.points.size()
                                     << " packet rays aimed at its " << aim.what << " went through it";
    EXPECT_EQ(disagreements, 0u) << shape << ": " << disagreements << " of " << aim.points.size()
                                 << " rays aimed at its " << aim.what << " hit differently one by one and in packets";
  }
}

// A closed mesh with shared vertices: an octahedron subdivided `levels`
// times, projected onto a sphere (no seam, no poles, no duplicated vertex).
void addGeodesicSphere(SceneBuilder& b, uint32_t material, int levels) {
  std::vector<vec3> p = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<uint32_t> idx = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> middle;
    auto mid = [&](uint32_t i, uint32_t j) {
      const auto key = std::minmax(i, j);
      auto it = middle.find(key);
      if (it != middle.end()) return it->second;
      p.push_back(glm::normalize(p[i] + p[j]));
      return middle[key] = uint32_t(p.size() - 1);
    };
    std::vector<uint32_t> next;
    for (size_t t = 0; t < idx.size(); t += 3) {
      const uint32_t a = idx[t], b2 = idx[t + 1], c = idx[t + 2];
      const uint32_t ab = mid(a, b2), bc = mid(b2, c), ca = mid(c, a);
      next.insert(next.end(), {a, ab, ca, ab, b2, bc, ca, bc, c, ab, bc, ca});
    }
    idx = next;
  }
  for (vec3& v : p) v = 1.7f * v + vec3(0.31f, -0.22f, 0.13f);  // coordinates that are not round
  b.addMesh(p, {}, {}, idx, material);
}

// A box of eight shared corners and twelve triangles.
void addClosedBox(SceneBuilder& b, uint32_t material, const vec3& lo, const vec3& hi) {
  std::vector<vec3> p;
  for (int k = 0; k < 8; ++k) p.push_back(vec3(k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z));
  const std::vector<uint32_t> idx = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                     2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  b.addMesh(p, {}, {}, idx, material);
}

TEST(Watertight, FromInsideAClosedSphereRaysAtSharedEdgesAllHitAndAtVerticesAllBut0_5Percent) {
  for (const vec3& eye : {vec3(0.31f, -0.22f, 0.13f), vec3(0.123f, -0.31f, 0.07f), vec3(0.9f, 0.5f, -0.4f)}) {
    SceneBuilder b;
    const uint32_t m = b.addMaterial(Material{});
    addGeodesicSphere(b, m, 5);  // 8192 triangles, vertices where 4 and 6 meet
    const auto scene = b.build();
    expectEveryRayHits(*scene, eye, "sphere");
  }
}

TEST(Watertight, FromInsideAClosedBoxRaysAtItsEdgesAllHitAndAtItsCornersAllBut0_5Percent) {
  SceneBuilder b;
  const uint32_t m = b.addMaterial(Material{});
  const vec3 lo(0.37f, -1.21f, 2.03f), hi(1.67f, -0.31f, 3.73f);
  addClosedBox(b, m, lo, hi);
  const auto scene = b.build();
  for (const vec3& eye : {0.5f * (lo + hi), lo + vec3(0.1f, 0.8f, 0.3f)}) expectEveryRayHits(*scene, eye, "box");
}

}  // namespace
}  // namespace tessera
