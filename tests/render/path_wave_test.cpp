// Tracing a tile's paths together (path_wave.h) changes how rays reach Embree,
// never what any sample computes: the packet calls give every ray the hit of
// a one-ray call, bit for bit, and a wave gives every sample the radiance
// that pathRadiance gives it alone, so a tile's sums are the same bits either
// way, with the same ray counts, for every strategy and both samplers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "render/path_wave.h"
#include "render/render.h"
#include "render/scene_builder.h"
#include "one_path_reference.h"

namespace tessera {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Every kind of vertex and light: diffuse and glossy walls, an area light, a
// point, a spot and a sun, and a sky with a bright patch (importance sampled).
// With `glass`, also glass of every kind: a smooth absorbing volume, a rough
// volume, a rough thin sheet and a half-Phong, half-glass mixture.
std::unique_ptr<Scene> everythingScene(bool glass = false) {
  SceneBuilder b;
  Material white;
  white.kdFactor = Color(0.7f);
  Material glossy;
  glossy.kdFactor = Color(0.1f, 0.3f, 0.2f);
  glossy.ksConstant = Color(0.5f);
  glossy.exponent = 200.0f;
  Material light;
  light.kdFactor = Color(0.0f);
  light.emission = Color(6.0f, 5.0f, 4.0f);
  const uint32_t w = b.addMaterial(white), g = b.addMaterial(glossy), l = b.addMaterial(light);
  b.addQuad(vec3(-1, 0, 1), vec3(2, 0, 0), vec3(0, 0, -2), w);  // floor
  b.addQuad(vec3(-1, 0, -1), vec3(2, 0, 0), vec3(0, 2, 0), g);  // back wall, glossy
  b.addQuad(vec3(-1, 0, 1), vec3(0, 0, -2), vec3(0, 2, 0), w);  // left wall
  b.addQuad(vec3(-0.3f, 1.9f, -0.3f), vec3(0.6f, 0, 0), vec3(0, 0, 0.6f), l);
  b.addSphere(vec3(0.3f, 0.4f, -0.2f), 0.4f, g, 12);
  if (glass) {
    Material smooth;
    smooth.transmission = 1.0f;
    smooth.thinWalled = false;
    smooth.attenuation = Color(0.5f, 1.0f, 2.0f);
    Material rough = smooth;
    rough.glassRoughness = 0.4f;
    Material sheet;
    sheet.transmission = 1.0f;
    sheet.glassRoughness = 0.3f;
    sheet.transmissionTint = Color(0.9f, 0.6f, 0.3f);
    Material mixed = glossy;
    mixed.transmission = 0.5f;
    mixed.thinWalled = false;
    b.addSphere(vec3(-0.5f, 0.3f, 0.3f), 0.3f, b.addMaterial(smooth), 12);
    b.addSphere(vec3(0.1f, 1.2f, 0.2f), 0.25f, b.addMaterial(rough), 10);
    b.addSphere(vec3(0.6f, 0.3f, 0.5f), 0.25f, b.addMaterial(mixed), 10);
    b.addQuad(vec3(-0.8f, 0.1f, 0.9f), vec3(0.5f, 0, 0), vec3(0, 0.8f, -0.2f), b.addMaterial(sheet));
  }
  PunctualLight point;
  point.position = vec3(0.6f, 1.2f, 0.5f);
  point.intensity = Color(1.0f, 2.0f, 3.0f);
  b.addPunctualLight(point);
  PunctualLight spot;
  spot.type = PunctualType::Spot;
  spot.position = vec3(-0.5f, 1.5f, 0.8f);
  spot.direction = glm::normalize(vec3(0.3f, -1.0f, -0.4f));
  spot.cosInner = 0.9f;
  spot.cosOuter = 0.7f;
  spot.intensity = Color(3.0f);
  b.addPunctualLight(spot);
  PunctualLight sun;
  sun.type = PunctualType::Directional;
  sun.direction = glm::normalize(vec3(0.2f, -1.0f, -0.3f));
  sun.intensity = Color(0.5f);
  b.addPunctualLight(sun);
  FloatImage sky;
  sky.width = 16;
  sky.height = 8;
  sky.channels = 3;
  sky.pixels.assign(16 * 8 * 3, 0.3f);
  for (int c = 0; c < 3; ++c) sky.pixels[(2 * 16 + 5) * 3 + c] = 500.0f;
  b.setEnvironment(Environment(sky, EnvironmentOptions{}, "test sky"));
  Camera cam;
  cam.position = vec3(0, 1, 3.5f);
  cam.yfov = 0.9f;
  b.setCamera(cam);
  return b.build();
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

struct TileCase {
  const char* what;
  TileRect rect;
  SampleRange samples;
  int maxDepth;
};

void expectWaveEqualsOnePathAtATime(const Scene& scene) {
  const TileCase cases[] = {
      // The whole 37x23 image x 11 samples: many waves, the last one partial.
      {"whole image, samples 3-13", TileRect{0, 0, 37, 23}, SampleRange{3, 14}, 256},
      // A tile away from the origin, in a first pass of one sample per pixel.
      {"inner tile, sample 0", TileRect{5, 3, 29, 20}, SampleRange{0, 1}, 256},
      // Paths cut by the depth limit.
      {"inner tile, max depth 2", TileRect{11, 7, 20, 23}, SampleRange{1, 5}, 2},
  };
  struct Technique {
    Strategy strategy;
    TriangleSampling triangles;
  };
  const Technique techniques[] = {{Strategy::Mis, TriangleSampling::Area},
                                  {Strategy::Bsdf, TriangleSampling::Area},
                                  {Strategy::Light, TriangleSampling::Area},
                                  {Strategy::Mis, TriangleSampling::SolidAngle},
                                  {Strategy::Light, TriangleSampling::SolidAngle},
                                  // The default: area and solid-angle lights in one batch of lanes.
                                  {Strategy::Mis, TriangleSampling::Auto}};
  for (const TileCase& c : cases)
    for (const auto [strategy, triangles] : techniques)
      for (SamplerKind sampler : {SamplerKind::Sobol, SamplerKind::Independent}) {
        RenderSettings s;
        s.width = 37;
        s.height = 23;
        s.seed = 7;
        s.sampler = sampler;
        s.integrator.strategy = strategy;
        s.integrator.triangleSampling = triangles;
        s.integrator.rrStartDepth = 1;  // paths of very different lengths: waves thin out unevenly
        s.integrator.maxDepth = c.maxDepth;
        const Camera camera = cameraFor(scene, s);
        const TileResult wave = renderTile(scene, camera, s, c.rect, c.samples);
        const TileResult alone = onePathAtATime(scene, camera, s, c.rect, c.samples);
        const std::string what = std::string(c.what) + ", " + strategyName(strategy) + ", " +
                                 triangleSamplingName(triangles) +
                                 (sampler == SamplerKind::Sobol ? ", sobol" : ", independent");
        EXPECT_TRUE(sameBits(wave.sum, alone.sum)) << what;
        EXPECT_TRUE(sameBits(wave.sumSquares, alone.sumSquares)) << what;
        EXPECT_EQ(wave.nonFinite, alone.nonFinite) << what;
        EXPECT_EQ(wave.counters.paths, alone.counters.paths) << what;
        EXPECT_EQ(wave.counters.rays.intersect, alone.counters.rays.intersect) << what;
        EXPECT_EQ(wave.counters.rays.occluded, alone.counters.rays.occluded) << what;
        if (strategy != Strategy::Bsdf) {
          EXPECT_GT(wave.counters.rays.occluded, 0u) << what;  // shadow rays were traced
        }
      }
}

TEST(PathWave, TileSumsAreTheBitsOfOnePathAtATime) { expectWaveEqualsOnePathAtATime(*everythingScene()); }

// Glass adds delta vertices (no shadow ray), transmitted rays and Beer-Lambert
// attenuation: still one extendPath for both loops.
TEST(PathWave, TileSumsAreTheBitsOfOnePathAtATimeWithGlass) {
  const auto scene = everythingScene(/*glass=*/true);
  size_t glass = 0;
  for (const Triangle& t : scene->triangles) glass += scene->materials[t.material].isGlass();
  ASSERT_GT(glass, 0u);
  expectWaveEqualsOnePathAtATime(*scene);
}

// What glTF surfaces add: a normal-mapped glossy wall (tangents), a cut-out
// (texture alpha, MASK) and a stochastically transparent pane (BLEND) that
// Embree's filters decide in packets and one ray at a time alike, vertex
// colours, a metallic-roughness texture on TEXCOORD_1 through a transform.
std::unique_ptr<Scene> gltfSurfacesScene() {
  SceneBuilder b;
  auto image = [](int w, int h, int channels, std::function<float(int, int, int)> f) {
    FloatImage img;
    img.width = w;
    img.height = h;
    img.channels = channels;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < channels; ++c) img.pixels.push_back(f(x, y, c));
    return img;
  };
  Material wall;
  wall.kdFactor = Color(0.3f);
  wall.ksConstant = Color(0.5f);
  wall.exponent = 80.0f;
  wall.normalTexture.index = b.addTexture(Texture(
      image(8, 8, 3, [](int x, int y, int c) { return c == 2 ? 0.9f : 0.5f + 0.3f * std::sin(float(x + 2 * y + c)); }), false, {}));
  const uint32_t wallId = b.addMaterial(wall);
  VertexExtras tangents;
  tangents.tangents = {vec4(1, 0, 0, 1), vec4(1, 0, 0, 1), vec4(1, 0, 0, -1), vec4(1, 0, 0, 1)};
  b.addMesh({vec3(-1, 0, -1), vec3(1, 0, -1), vec3(1, 2, -1), vec3(-1, 2, -1)}, {},
            {vec2(0, 1), vec2(1, 1), vec2(1, 0), vec2(0, 0)}, {0, 1, 2, 0, 2, 3}, wallId, tangents);

  Material floor;
  floor.pbr = {Color(0.8f, 0.7f, 0.6f), 1.0f, 1.0f};
  floor.metallicRoughnessTexture.index = b.addTexture(
      Texture(image(4, 4, 3, [](int x, int y, int c) { return c == 0 ? 0.0f : float((x + y + c) % 3) / 2.0f; }), false, {}));
  floor.metallicRoughnessTexture.texCoord = 1;
  floor.metallicRoughnessTexture.transformed = true;
  floor.metallicRoughnessTexture.column0 = vec2(0.8f, 0.6f);
  floor.metallicRoughnessTexture.column1 = vec2(-0.6f, 0.8f);
  floor.metallicRoughnessTexture.offset = vec2(0.1f, 0.2f);
  VertexExtras floorExtras;
  floorExtras.colors = {vec4(1, 0.5f, 0.5f, 1), vec4(0.5f, 1, 0.5f, 1), vec4(0.5f, 0.5f, 1, 1), vec4(1)};
  floorExtras.uvs1 = {vec2(0, 0), vec2(3, 0), vec2(3, 3), vec2(0, 3)};
  b.addMesh({vec3(-1, 0, 1), vec3(1, 0, 1), vec3(1, 0, -1), vec3(-1, 0, -1)}, {}, {}, {0, 1, 2, 0, 2, 3},
            b.addMaterial(floor), floorExtras);

  Material leaf;
  leaf.kdFactor = Color(0.2f, 0.6f, 0.1f);
  leaf.alphaMode = AlphaMode::Mask;
  TextureSampler nearest;
  nearest.nearest = true;
  leaf.baseColorTexture.index = b.addTexture(
      Texture(image(4, 4, 4, [](int x, int y, int c) { return c == 3 ? float((x * 3 + y) % 4) / 3.0f : 1.0f; }), true, nearest, true));
  b.addQuad(vec3(-0.6f, 0.2f, 0.2f), vec3(0.8f, 0, 0), vec3(0, 0.8f, 0.3f), b.addMaterial(leaf));
  Material pane;
  pane.kdFactor = Color(0.7f, 0.7f, 0.9f);
  pane.alphaMode = AlphaMode::Blend;
  pane.alpha = 0.4f;
  b.addQuad(vec3(0.1f, 0.1f, 0.5f), vec3(0.7f, 0, -0.2f), vec3(0, 1.2f, 0), b.addMaterial(pane));

  Material light;
  light.kdFactor = Color(0.0f);
  light.emission = Color(5.0f);
  b.addQuad(vec3(-0.3f, 1.9f, -0.3f), vec3(0.6f, 0, 0), vec3(0, 0, 0.6f), b.addMaterial(light));
  PunctualLight sun;
  sun.type = PunctualType::Directional;
  sun.direction = glm::normalize(vec3(0.3f, -1.0f, -0.5f));
  sun.intensity = Color(1.5f);
  b.addPunctualLight(sun);
  Camera cam;
  cam.position = vec3(0, 1, 3.5f);
  cam.yfov = 0.9f;
  b.setCamera(cam);
  return b.build();
}

TEST(PathWave, TileSumsAreTheBitsOfOnePathAtATimeWithGltfSurfaces) {
  const auto scene = gltfSurfacesScene();
  ASSERT_FALSE(scene->tangents.empty());
  ASSERT_FALSE(scene->colors.empty());
  expectWaveEqualsOnePathAtATime(*scene);
}

TEST(PathWave, AWaveOfOnePathIsThatPath) {
  const auto scene = everythingScene();
  RenderSettings s;
  const Camera camera = cameraFor(*scene, s);
  const ImagePlane plane = camera.imagePlane(s.width, s.height);
  const PixelSampler pixel(s.sampler, s.seed, 1234);
  for (uint32_t i = 0; i < 32; ++i) {
    Sampler a(pixel, i), b(pixel, i);
    const vec2 ja = a.get2D(), jb = b.get2D();
    PathCounters ca, cb;
    const Color alone = pathRadiance(*scene, s.integrator, plane.ray(100.0f + ja.x, 300.0f + ja.y), a, ca);
    PathState path(plane.ray(100.0f + jb.x, 300.0f + jb.y));
    traceWave(*scene, s.integrator, &path, &b, 1, cb);
    EXPECT_EQ(std::memcmp(&alone, &path.radiance, sizeof(Color)), 0) << "sample " << i;
    EXPECT_FALSE(path.alive);
    EXPECT_EQ(a.dimension(), b.dimension()) << "both drew the same numbers";
    EXPECT_EQ(ca.rays.intersect, cb.rays.intersect);
    EXPECT_EQ(ca.rays.occluded, cb.rays.occluded);
  }
}

bool sameHit(const SurfacePoint& a, const SurfacePoint& b) {
  return std::memcmp(&a.p, &b.p, sizeof(vec3)) == 0 && std::memcmp(&a.ng, &b.ng, sizeof(vec3)) == 0 &&
         std::memcmp(&a.ns, &b.ns, sizeof(vec3)) == 0 && std::memcmp(&a.uv, &b.uv, sizeof(vec2)) == 0 &&
         a.triangle == b.triangle && a.material == b.material;
}

TEST(PathWave, PacketCallsGiveEachRayItsOneRayResult) {
  for (const bool surfaces : {false, true}) {
  SCOPED_TRACE(surfaces ? "glTF surfaces (coverage filters)" : "everything scene");
  const auto scene = surfaces ? gltfSurfacesScene() : everythingScene();
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  size_t hits = 0, misses = 0, blocked = 0, clear = 0;
  for (int round = 0; round < 4000; ++round) {
    const int n = 1 + round % Scene::kPacketSize;  // partial packets too
    Scene::Segment rays[Scene::kPacketSize];
    for (int k = 0; k < n; ++k) {
      // Origins inside and around the box; bounded and unbounded segments.
      rays[k].origin = vec3(1.5f * u(rng), 1.0f + 1.5f * u(rng), 1.5f * u(rng));
      rays[k].direction = vec3(u(rng), u(rng), u(rng));
      rays[k].tMax = (k % 3 == 0) ? kInf : 0.5f + u(rng) * 0.4f;
    }
    SurfacePoint packetHits[Scene::kPacketSize];
    bool found[Scene::kPacketSize], packetBlocked[Scene::kPacketSize];
    RayCounters packetCounters, oneCounters;
    scene->intersectPacket(rays, n, packetHits, found, packetCounters);
    scene->occludedPacket(rays, n, packetBlocked, packetCounters);
    for (int k = 0; k < n; ++k) {
      SurfacePoint one;
      const bool oneFound = scene->intersect(rays[k].origin, rays[k].direction, rays[k].tMax, one, oneCounters);
      ASSERT_EQ(found[k], oneFound) << "round " << round << " lane " << k;
      if (oneFound) {
        EXPECT_TRUE(sameHit(packetHits[k], one)) << "round " << round << " lane " << k;
      }
      (oneFound ? hits : misses)++;
      const bool oneBlocked = scene->occluded(rays[k].origin, rays[k].direction, rays[k].tMax, oneCounters);
      ASSERT_EQ(packetBlocked[k], oneBlocked) << "round " << round << " lane " << k;
      (oneBlocked ? blocked : clear)++;
    }
    EXPECT_EQ(packetCounters.intersect, oneCounters.intersect);
    EXPECT_EQ(packetCounters.occluded, oneCounters.occluded);
  }
  // Both outcomes are well represented, so the comparison means something.
  EXPECT_GT(hits, 2000u);
  EXPECT_GT(misses, 2000u);
  EXPECT_GT(blocked, 2000u);
  EXPECT_GT(clear, 2000u);
  }
}

}  // namespace
}  // namespace tessera
