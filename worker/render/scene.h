#pragma once
// A scene ready to render: world-space triangles with their materials,
// punctual lights, an optional environment, a camera, the Embree BVH and the
// light-selection table. Built by SceneBuilder (scene_builder.h), which the
// glTF loader and the tests use alike.
#include <embree3/rtcore.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "camera.h"
#include "dielectric.h"
#include "counters.h"
#include "environment.h"
#include "lights.h"
#include "material.h"
#include "texture.h"

namespace tessera {

struct Triangle {
  uint32_t v[3];
  uint32_t material;
};

enum class PunctualType { Point, Spot, Directional };

struct PunctualLight {
  PunctualType type = PunctualType::Point;
  vec3 position{0.0f};
  vec3 direction{0, 0, -1};  // where the light shines (spot, directional), unit
  Color intensity{1.0f};     // W/sr for point and spot; irradiance W/m^2 for directional
  float cosInner = 1.0f, cosOuter = 0.0f;  // spot cone (glTF inner/outer cone angles)
  std::string name;
};

// Where a ray met a surface, with everything shading needs.
struct SurfacePoint {
  vec3 p;
  vec3 ng;  // unit geometric normal, counter-clockwise winding (the emitting side)
  vec3 ns;  // unit interpolated shading normal, on the side of ng
  vec2 uv;
  vec2 barycentric;  // (b1, b2) on the triangle, for the optional vertex attributes; set only where
                     // the material reads them (Material::surfaceDetail)
  uint32_t triangle;
  const Material* material;
};

class Scene {
 public:
  Scene();
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // Geometry and appearance, filled by SceneBuilder before commit().
  std::vector<vec3> positions;
  std::vector<vec3> normals;  // per vertex; zero where the mesh has none
  std::vector<vec2> uvs;      // per vertex
  // Optional per-vertex attributes, empty unless some mesh needs them (a
  // feature the scene does not use costs it nothing): COLOR_0 (RGBA, 1 where
  // a mesh has none), TEXCOORD_1 (where a texture names it), and tangents
  // (xyz, w = bitangent sign) where a material has a normal map.
  std::vector<vec4> colors;
  std::vector<vec2> uvs1;
  std::vector<vec4> tangents;
  std::vector<Triangle> triangles;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<PunctualLight> punctualLights;
  std::optional<Environment> environment;
  std::optional<Camera> camera;  // the file's camera; none -> frame the bounds
  size_t cameraCount = 0;        // cameras the file places in its default scene
  std::vector<std::string> warnings;

  // Builds the BVH and the light table; call once, after everything is set.
  // (scene_trace.cpp, with the Embree half of the class.)
  void commit();
  // The same without the BVH: everything but the ray queries, for
  // tessera-validate, which reports what a file holds and links no Embree.
  void commitWithoutTracing();

  vec3 boundsMin() const { return lo_; }
  vec3 boundsMax() const { return hi_; }
  size_t emissiveTriangleCount() const;
  const LightSet& lights() const { return lights_; }
  Camera cameraFor(int width, int height) const;

  // Nearest hit along origin + t dir, t in (0, tMax).
  bool intersect(const vec3& origin, const vec3& dir, float tMax, SurfacePoint& hit, RayCounters& c) const;
  bool occluded(const vec3& origin, const vec3& dir, float tMax, RayCounters& c) const;

  // Up to kPacketSize rays at once, through Embree's packet traversal
  // (rtcIntersect8 / rtcOccluded8), which on the path tracer's incoherent
  // rays gives 1.2-1.4x (nearest hit) and 1.6-1.8x (occlusion) the rays/s of
  // one-ray calls in the Cornell boxes, 1.0-1.1x in the probe scene, where
  // half the rays miss (tessera-bench-render, "raw packets"). Each lane does the
  // arithmetic of a one-ray call: with this Embree, each ray gets the same
  // hit bit for bit, ties at shared edges and vertices included
  // (path_wave_test.cpp, watertight_test.cpp check it).
  static constexpr int kPacketSize = 8;
  struct Segment {
    vec3 origin, direction;
    float tMax;
  };
  void intersectPacket(const Segment* rays, int count, SurfacePoint* hits, bool* found, RayCounters& c) const;
  void occludedPacket(const Segment* rays, int count, bool* blocked, RayCounters& c) const;

  SurfacePoint surfacePoint(uint32_t tri, float b1, float b2) const {
    SurfacePoint sp;
    fillSurfacePoint(tri, b1, b2, sp);
    return sp;
  }
  // The same, written in place (a hit's point is built where the caller keeps it).
  void fillSurfacePoint(uint32_t tri, float b1, float b2, SurfacePoint& sp) const;
  // A point sampled on an emitter: what emission needs (position, geometric
  // normal, texture coordinates, material), without interpolating the shading
  // normal, which nothing reads there (ns is set to ng).
  SurfacePoint emitterPoint(uint32_t tri, float b1, float b2) const;
  // Barycentrics pulled a relative 1e-5 inside the triangle. A point exactly on
  // an edge also lies on the plane of the neighbour that shares it, and a ray
  // spawned there (offset along its own normal only) could meet that
  // neighbour from behind at t ~ 0 and leak through a concave corner.
  static vec2 insideTriangle(float b1, float b2);
  float triangleArea(uint32_t tri) const { return triangleAreas_[tri]; }
  const vec3& triangleNormal(uint32_t tri) const { return triangleNormals_[tri]; }  // unit; zero when degenerate
  PhongBrdf brdfAt(const SurfacePoint& sp) const;
  PhongBrdf detailedBrdfAt(const SurfacePoint& sp) const;
  // Coverage of a MASK or BLEND material at a point on triangle `tri` (1 for opaque ones).
  float alphaAt(uint32_t tri, vec2 barycentric) const;
  // The probability that a ray stopping at that point is not let through by
  // the coverage filters: 0 or 1 (MASK), alpha (BLEND), 1 (opaque). Light
  // sampling of an emitter weighs its emission by it, so that it estimates
  // what BSDF-sampled rays find there.
  float coverage(uint32_t tri, vec2 barycentric) const;
  // The texture coordinates a texture reference reads at sp (its set, transformed).
  vec2 textureCoordinates(const TextureRef& ref, const SurfacePoint& sp) const;
  vec4 vertexColor(const SurfacePoint& sp) const;
  // A glass material's BSDF at sp (sp.material->isGlass()), for a viewer on
  // the front (`outside`: the side of ng) or the back of the surface.
  GlassBsdf glassAt(const SurfacePoint& sp, bool outside) const;
  Color emissionAt(const SurfacePoint& sp) const;
  // Emitted radiance leaving sp towards direction w (unit), honouring one-sided emitters.
  Color emittedTowards(const SurfacePoint& sp, const vec3& w) const;

 private:
  // Per triangle, computed once at commit: unit geometric normal (zero when degenerate) and area.
  std::vector<vec3> triangleNormals_;
  std::vector<uint8_t> flatShading_;  // the three vertex normals are equal: no interpolation needed
  std::vector<float> triangleAreas_;
  // Position, geometric normal, texture coordinates and material at
  // barycentrics (b1, b2): all of a SurfacePoint but the shading normal.
  void fillPointGeometry(uint32_t tri, float b1, float b2, SurfacePoint& sp) const;
  // The SurfacePoint of an Embree hit on triangle `tri` at barycentrics (u, v), for a ray along d.
  void makeHit(uint32_t tri, float u, float v, const vec3& d, SurfacePoint& hit) const;
  // The shading normal bent by the material's normal map (tangent space).
  vec3 normalMapped(const SurfacePoint& sp, const vec3& ns) const;
  // Embree filters for cut-outs and stochastic transparency, installed only
  // when some material is MASK or BLEND.
  static void coverageFilter(const RTCFilterFunctionNArguments* args);
  bool hasCoverage_ = false;
  void commitGeometry();  // commit's part before the BVH
  void buildTracing();
  void (*releaseTracing_)(Scene&) = nullptr;
  RTCDevice device_ = nullptr;
  RTCScene rtcScene_ = nullptr;
  vec3 lo_{0.0f}, hi_{0.0f};
  LightSet lights_;
  bool committed_ = false;
};

}  // namespace tessera
