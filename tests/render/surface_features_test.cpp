// What real glTF scenes use, at the level of the render core (scene.h,
// texture.h, tangent_frames.h), each against a value worked out by hand:
// normal maps bend the shading normal exactly as tangent space says, cut-outs
// show what is behind them (to shadow rays too), stochastic transparency lets
// the right share of rays through and is the same bits however traced,
// vertex colours multiply the base colour, and a metallic-roughness texture
// makes the glTF -> Phong mapping per hit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "render/path_wave.h"
#include "render/pbr_mapping.h"
#include "render/render.h"
#include "render/scene_builder.h"
#include "render/tangent_frames.h"

namespace tessera {
namespace {

FloatImage constantImage(int w, int h, std::vector<float> texel) {
  FloatImage img;
  img.width = w;
  img.height = h;
  img.channels = int(texel.size());
  for (int i = 0; i < w * h; ++i) img.pixels.insert(img.pixels.end(), texel.begin(), texel.end());
  return img;
}

Camera lookingDown(float height = 2.0f) {
  return Camera::lookAt(vec3(0, 0, height), vec3(0, 0, 0), vec3(0, 1, 0), 0.3f);
}

// A unit square in z = 0 facing +Z (u along +X, v down the image = along -Y),
// with tangents (1, 0, 0, +1) where asked.
void addSquare(SceneBuilder& b, uint32_t material, bool withTangents, float z = 0.0f, float half = 0.5f) {
  VertexExtras extras;
  if (withTangents) extras.tangents.assign(4, vec4(1, 0, 0, 1));
  b.addMesh({vec3(-half, -half, z), vec3(half, -half, z), vec3(half, half, z), vec3(-half, half, z)},
            {vec3(0, 0, 1), vec3(0, 0, 1), vec3(0, 0, 1), vec3(0, 0, 1)},
            {vec2(0, 1), vec2(1, 1), vec2(1, 0), vec2(0, 0)}, {0, 1, 2, 0, 2, 3}, material, extras);
}

PunctualLight sunFrom(const vec3& towardsLight, float irradiance) {
  PunctualLight sun;
  sun.type = PunctualType::Directional;
  sun.direction = -glm::normalize(towardsLight);
  sun.intensity = Color(irradiance);
  return sun;
}

// The mean radiance of a small image: light sampling of a sun on a
// Lambertian surface gives every sample the same value, so it is exact.
Color meanRadiance(const Scene& scene, Strategy strategy = Strategy::Light, int size = 8, uint32_t spp = 4) {
  RenderSettings s;
  s.width = s.height = size;
  s.spp = spp;
  s.integrator.strategy = strategy;
  const Film film = renderImage(scene, s, 8, 1);
  const std::vector<float> m = film.mean();
  Color sum(0.0f);
  for (size_t i = 0; i < m.size(); i += 3) sum += Color(m[i], m[i + 1], m[i + 2]);
  return sum / float(m.size() / 3);
}

TEST(NormalMap, ATiltedTangentSpaceNormalScalesRadianceByTheCosineRatio) {
  const float tilt = 0.5f, lightAngle = 0.9f;  // radians from the geometric normal, both towards +X
  for (const bool mapped : {false, true}) {
    SceneBuilder b;
    Material m;
    m.kdFactor = Color(0.6f);
    // Tangent space (sin a, 0, cos a) stored as RGB in [0, 1], read linear.
    const int tex = b.addTexture(Texture(constantImage(1, 1, {0.5f * (std::sin(tilt) + 1.0f), 0.5f, 0.5f * (std::cos(tilt) + 1.0f)}), false, {}));
    if (mapped) m.normalTexture.index = tex;
    addSquare(b, b.addMaterial(m), true);
    b.addPunctualLight(sunFrom(vec3(std::sin(lightAngle), 0, std::cos(lightAngle)), 1.0f));
    b.setCamera(lookingDown());
    const auto scene = b.build();
    const float expected = 0.6f / kPi * std::cos(mapped ? lightAngle - tilt : lightAngle);
    const Color L = meanRadiance(*scene);
    EXPECT_NEAR(L.r, expected, 2e-6f) << (mapped ? "normal-mapped" : "flat");
  }
}

TEST(NormalMap, ScaleAndBitangentSignFollowGltf) {
  // Tangent-space +Y (green) tilts towards the bitangent cross(N, T) w = +Y
  // for w = +1 and -Y for w = -1; scale multiplies x and y before normalising.
  const float y = 0.3f, scale = 2.0f;
  for (const float w : {1.0f, -1.0f}) {
    SceneBuilder b;
    Material m;
    m.kdFactor = Color(1.0f);
    m.normalTexture.index = b.addTexture(Texture(constantImage(1, 1, {0.5f, 0.5f * (y + 1.0f), 1.0f}), false, {}));
    m.normalScale = scale;
    VertexExtras extras;
    extras.tangents.assign(3, vec4(1, 0, 0, w));
    b.addMesh({vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0)}, {vec3(0, 0, 1), vec3(0, 0, 1), vec3(0, 0, 1)},
              {vec2(0), vec2(0), vec2(0)}, {0, 1, 2}, b.addMaterial(m), extras);
    const auto scene = b.build();
    const SurfacePoint sp = scene->surfacePoint(0, 0.25f, 0.25f);
    const vec3 want = glm::normalize(vec3(0.0f, w * y * scale, 1.0f));
    EXPECT_NEAR(sp.ns.x, want.x, 1e-3f);
    EXPECT_NEAR(sp.ns.y, want.y, 1e-2f) << "w = " << w;  // the texel is 8-bit-free here: only float rounding
    EXPECT_NEAR(sp.ns.z, want.z, 1e-2f);
    EXPECT_GT(sp.ns.y * w, 0.5f * std::abs(want.y)) << "the bitangent's sign";
  }
}

TEST(TangentFrames, GeneratedTangentsPointAlongUAndKnowTheirHandedness) {
  // The square of addSquare: u along +X, v down (= -Y): T = +X, and
  // cross(N, T) = +Y is up the image, so w = +1.
  const std::vector<vec3> p = {vec3(-1, -1, 0), vec3(1, -1, 0), vec3(1, 1, 0), vec3(-1, 1, 0)};
  const std::vector<vec3> n(4, vec3(0, 0, 1));
  const std::vector<uint32_t> idx = {0, 1, 2, 0, 2, 3};
  const std::vector<vec4> t = generateTangents(p, n, {vec2(0, 1), vec2(1, 1), vec2(1, 0), vec2(0, 0)}, idx);
  for (const vec4& v : t) {
    EXPECT_NEAR(v.x, 1.0f, 1e-5f);
    EXPECT_NEAR(v.y, 0.0f, 1e-5f);
    EXPECT_NEAR(v.z, 0.0f, 1e-5f);
    EXPECT_EQ(v.w, 1.0f);
  }
  // The texture mirrored left-right: T = -X, so cross(N, T) = -Y, while up
  // the image is still +Y: w = -1.
  const std::vector<vec4> m = generateTangents(p, n, {vec2(1, 1), vec2(0, 1), vec2(0, 0), vec2(1, 0)}, idx);
  for (const vec4& v : m) {
    EXPECT_NEAR(v.x, -1.0f, 1e-5f);
    EXPECT_EQ(v.w, -1.0f);
  }
  // No uv gradient: no frame to bend with.
  const std::vector<vec4> flat = generateTangents(p, n, std::vector<vec2>(4, vec2(0.5f)), idx);
  for (const vec4& v : flat) EXPECT_EQ(glm::dot(vec3(v), vec3(v)), 0.0f);
}

// A texture of two texels, alpha 0 on the left (u < 0.5) and 1 on the right, nearest.
int leftHalfCutOut(SceneBuilder& b) {
  FloatImage img;
  img.width = 2;
  img.height = 1;
  img.channels = 4;
  img.pixels = {1, 1, 1, 0, 1, 1, 1, 1};
  TextureSampler nearest;
  nearest.nearest = true;
  return b.addTexture(Texture(img, false, nearest, true));
}

// A lit floor, with a square above it between floor and camera (and sun).
std::unique_ptr<Scene> coverScene(AlphaMode mode, float alpha, bool withCover, int alphaTexture = 0) {
  SceneBuilder b;
  Material floor;
  floor.kdFactor = Color(0.5f);
  const uint32_t floorId = b.addMaterial(floor);
  b.addQuad(vec3(-2, -2, 0), vec3(4, 0, 0), vec3(0, 4, 0), floorId);
  Material cover;
  cover.kdFactor = Color(0.9f, 0.1f, 0.1f);
  cover.alphaMode = mode;
  cover.alpha = alpha;
  cover.alphaCutoff = 0.5f;
  if (alphaTexture) {
    cover.baseColorTexture.index = leftHalfCutOut(b);
  }
  if (withCover) addSquare(b, b.addMaterial(cover), false, 0.5f, 1.0f);
  b.addPunctualLight(sunFrom(vec3(0, 0, 1), 2.0f));
  b.setCamera(lookingDown(3.0f));
  return b.build();
}

TEST(Coverage, ACutOutShowsWhatIsBehindItAndCastsNoShadow) {
  // Below the cutoff the square is not there at all: the same bits as
  // without it, for camera rays and for the shadow rays from the floor.
  const auto without = coverScene(AlphaMode::Opaque, 1.0f, false);
  const auto cutOut = coverScene(AlphaMode::Mask, 0.2f, true);
  RenderSettings s;
  s.width = s.height = 8;
  s.spp = 4;
  for (Strategy st : {Strategy::Mis, Strategy::Light}) {
    s.integrator.strategy = st;
    EXPECT_EQ(renderImage(*without, s, 8, 1).mean(), renderImage(*cutOut, s, 8, 1).mean()) << strategyName(st);
  }
  // At or above the cutoff it is an opaque red square: it hides the floor.
  const Color covered = meanRadiance(*coverScene(AlphaMode::Mask, 0.8f, true));
  EXPECT_NEAR(covered.r, 0.9f / kPi * 2.0f, 1e-5f);
  EXPECT_NEAR(covered.g, 0.1f / kPi * 2.0f, 1e-5f);
  EXPECT_NEAR(meanRadiance(*without).r, 0.5f / kPi * 2.0f, 1e-5f);
}

TEST(Coverage, TextureAlphaCutsOutPerTexel) {
  const auto scene = coverScene(AlphaMode::Mask, 1.0f, true, 1);
  // Left half (u < 0.5, x < 0) cut out: rays there reach the floor.
  SurfacePoint hit;
  RayCounters c;
  ASSERT_TRUE(scene->intersect(vec3(-0.5f, 0, 3), vec3(0, 0, -1), 10.0f, hit, c));
  EXPECT_NEAR(hit.p.z, 0.0f, 1e-6f) << "through the cut-out to the floor";
  ASSERT_TRUE(scene->intersect(vec3(0.5f, 0, 3), vec3(0, 0, -1), 10.0f, hit, c));
  EXPECT_NEAR(hit.p.z, 0.5f, 1e-6f) << "stopped by the opaque half";
  EXPECT_FALSE(scene->occluded(vec3(-0.5f, 0, 0.01f), vec3(0, 0, 1), 10.0f, c)) << "shadow rays see through";
  EXPECT_TRUE(scene->occluded(vec3(0.5f, 0, 0.01f), vec3(0, 0, 1), 10.0f, c));
}

TEST(Coverage, BlendLetsOneMinusAlphaOfTheRaysThroughAndIsDeterministic) {
  const float alpha = 0.3f;
  const auto scene = coverScene(AlphaMode::Blend, alpha, true);
  RenderSettings s;
  s.width = s.height = 32;
  s.spp = 16;
  s.integrator.strategy = Strategy::Light;
  s.integrator.maxDepth = 1;  // direct light only: the light between floor and square's underside is not in the sum
  const Film a = renderImage(*scene, s, 8, 1), b = renderImage(*scene, s, 5, 2);
  EXPECT_EQ(a.mean(), b.mean()) << "the same bits for another tile size and thread count";
  // Each camera ray stops at the square with probability alpha (red, lit
  // directly by the sun behind the camera); otherwise it reaches the floor,
  // whose shadow ray passes the square with probability 1 - alpha.
  const double E = 2.0, red = 0.9 / kPi * E, floor = 0.5 / kPi * E;
  const double expected = alpha * red + (1 - alpha) * (1 - alpha) * floor;
  const std::vector<float> m = a.mean();
  double sum = 0.0;
  for (size_t i = 0; i < m.size(); i += 3) sum += m[i];
  const double n = double(m.size() / 3) * s.spp;
  // Per sample the value is red, floor or 0: its variance bounds the error of the mean.
  const double second = alpha * red * red + (1 - alpha) * (1 - alpha) * floor * floor;
  const double sigma = std::sqrt((second - expected * expected) / n);
  EXPECT_NEAR(sum / double(m.size() / 3), expected, 5.0 * sigma);
  EXPECT_GT(sigma, 0.0);
}

TEST(Coverage, ACutOutOrTransparentEmitterLightsTheSameByEitherTechnique) {
  // An emitter whose left half is cut out (MASK) or that is half transparent
  // (BLEND), over a floor: light sampling must weigh its emission by the
  // coverage, or it would count what BSDF-sampled rays pass through.
  for (const AlphaMode mode : {AlphaMode::Mask, AlphaMode::Blend}) {
    SCOPED_TRACE(mode == AlphaMode::Mask ? "MASK" : "BLEND");
    SceneBuilder b;
    Material floor;
    floor.kdFactor = Color(0.5f);
    b.addQuad(vec3(-2, -2, 0), vec3(4, 0, 0), vec3(0, 4, 0), b.addMaterial(floor));
    Material lamp;
    lamp.kdFactor = Color(0.0f);
    lamp.emission = Color(4.0f);
    lamp.alphaMode = mode;
    lamp.alpha = mode == AlphaMode::Blend ? 0.5f : 1.0f;
    if (mode == AlphaMode::Mask) {
      lamp.baseColorTexture.index = leftHalfCutOut(b);
    }
    // Facing down (-Z) at z = 1.
    b.addMesh({vec3(-1, -1, 1), vec3(1, -1, 1), vec3(1, 1, 1), vec3(-1, 1, 1)}, {}, {vec2(0, 1), vec2(1, 1), vec2(1, 0), vec2(0, 0)},
              {0, 2, 1, 0, 3, 2}, b.addMaterial(lamp));
    b.setCamera(Camera::lookAt(vec3(0.3f, -2.5f, 0.6f), vec3(0, 0, 0), vec3(0, 0, 1), 1.2f));
    const auto scene = b.build();
    double mean[2], var[2];
    int i = 0;
    for (const Strategy st : {Strategy::Light, Strategy::Bsdf}) {
      RenderSettings s;
      s.width = s.height = 16;
      s.spp = 64;
      s.seed = 5 + i;
      s.sampler = SamplerKind::Independent;
      s.integrator.strategy = st;
      s.integrator.maxDepth = 1;  // the floor's direct light
      const Film film = renderImage(*scene, s, 8, 1);
      double m = 0, v = 0;
      const double n = double(film.sums().size() / 3);
      for (size_t k = 0; k < film.sums().size(); k += 3) {
        const double c = film.counts()[k / 3], pm = film.sums()[k] / c;
        m += pm;
        v += std::max(0.0, (film.sumSquares()[k] - c * pm * pm) / (c - 1.0)) / c;
      }
      mean[i] = m / n;
      var[i] = v / (n * n);
      ++i;
    }
    EXPECT_LT(std::abs(mean[0] - mean[1]) / std::sqrt(var[0] + var[1]), 4.5)
        << "light " << mean[0] << " vs bsdf " << mean[1];
  }
}

TEST(TextureLookup, CoordinatesFarOutsideTheImageStayFinite) {
  // A KHR_texture_transform scale of 1e38 must not turn into infinities or NaN texels.
  FloatImage img;
  img.width = img.height = 4;
  img.channels = 3;
  for (int i = 0; i < 16; ++i) img.pixels.insert(img.pixels.end(), {float(i) / 16.0f, 0.5f, 1.0f});
  for (const Wrap w : {Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge})
    for (const bool nearest : {false, true}) {
      TextureSampler sampler;
      sampler.wrapS = sampler.wrapT = w;
      sampler.nearest = nearest;
      const Texture t(img, false, sampler);
      for (const vec2 uv : {vec2(1e38f, 0.3f), vec2(-3e37f, 2e9f), vec2(0.3f, 1e20f)}) {
        const Color c = t.lookup(uv);
        EXPECT_TRUE(isFinite(c) && c.r >= 0.0f && c.r <= 1.0f) << uv.x << ", " << uv.y;
      }
    }
}

TEST(VertexColor, MultipliesTheBaseColourAndItsAlphaTheCoverage) {
  SceneBuilder b;
  Material m;
  m.kdFactor = Color(0.8f);
  const uint32_t id = b.addMaterial(m);
  VertexExtras extras;
  extras.colors.assign(3, vec4(0.25f, 0.5f, 1.0f, 0.7f));
  b.addMesh({vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0)}, {}, {}, {0, 1, 2}, id, extras);
  // A second mesh without colours gets white.
  b.addMesh({vec3(0, 0, 1), vec3(1, 0, 1), vec3(0, 1, 1)}, {}, {}, {0, 1, 2}, id);
  const auto scene = b.build();
  const PhongBrdf coloured = scene->brdfAt(scene->surfacePoint(0, 0.2f, 0.3f));
  EXPECT_NEAR(coloured.kd.r, 0.8f * 0.25f, 1e-6f);
  EXPECT_NEAR(coloured.kd.g, 0.8f * 0.5f, 1e-6f);
  EXPECT_NEAR(coloured.kd.b, 0.8f, 1e-6f);
  EXPECT_EQ(scene->brdfAt(scene->surfacePoint(1, 0.2f, 0.3f)).kd, Color(0.8f));
  EXPECT_EQ(scene->alphaAt(0, vec2(0.2f, 0.3f)), 1.0f) << "an opaque material ignores alpha";
}

TEST(MetallicRoughnessTexture, MakesTheMappingPerHit) {
  SceneBuilder b;
  Material m;
  m.pbr = {Color(0.9f, 0.6f, 0.3f), 1.0f, 1.0f};
  // Left texel: G roughness 0.2, B metallic 1; right texel: rough dielectric.
  FloatImage img;
  img.width = 2;
  img.height = 1;
  img.channels = 3;
  img.pixels = {0.0f, 0.2f, 1.0f, 0.0f, 1.0f, 0.0f};
  TextureSampler nearest;
  nearest.nearest = true;
  m.metallicRoughnessTexture.index = b.addTexture(Texture(img, false, nearest));
  addSquare(b, b.addMaterial(m), false);
  const auto scene = b.build();
  // Triangle 0 is (0,1,2): barycentrics (0.8, 0.1) lie near corner 1 (u = 1), (0.05, 0.05) near corner 0 (u = 0).
  const PhongBrdf metal = scene->brdfAt(scene->surfacePoint(0, 0.05f, 0.05f));
  const PhongBrdf want = phongFromMetallicRoughness(Color(0.9f, 0.6f, 0.3f), 1.0f, 0.2f);
  EXPECT_EQ(metal.kd, want.kd);
  EXPECT_EQ(metal.ks, want.ks);
  EXPECT_EQ(metal.exponent, want.exponent);
  EXPECT_EQ(metal.kd, Color(0.0f)) << "a metal has no diffuse lobe";
  const PhongBrdf rough = scene->brdfAt(scene->surfacePoint(0, 0.8f, 0.1f));
  EXPECT_NEAR(rough.kd.r, 0.9f, 1e-6f) << "metallic 0, roughness 1: Lambertian with the base colour";
  EXPECT_EQ(rough.ks, Color(0.0f));
}

TEST(TextureRef, TransformAndSecondTexCoordSet) {
  SceneBuilder b;
  Material m;
  // A texture read through TEXCOORD_1: the surface keeps its barycentrics for it.
  m.baseColorTexture.index = b.addTexture(Texture(constantImage(1, 1, {1, 1, 1}), false, {}));
  m.baseColorTexture.texCoord = 1;
  const uint32_t id = b.addMaterial(m);
  VertexExtras extras;
  extras.uvs1 = {vec2(10, 20), vec2(11, 20), vec2(10, 21)};
  b.addMesh({vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0)}, {}, {vec2(0, 0), vec2(1, 0), vec2(0, 1)}, {0, 1, 2}, id,
            extras);
  const auto scene = b.build();
  const SurfacePoint sp = scene->surfacePoint(0, 0.5f, 0.25f);
  TextureRef first;
  EXPECT_EQ(scene->textureCoordinates(first, sp), vec2(0.5f, 0.25f));
  TextureRef second;
  second.texCoord = 1;
  EXPECT_EQ(scene->textureCoordinates(second, sp), vec2(10.5f, 20.25f));
  TextureRef moved;
  moved.transformed = true;
  moved.offset = vec2(0.5f, -1.0f);
  moved.column0 = vec2(2, 0);
  moved.column1 = vec2(0, 3);
  EXPECT_EQ(scene->textureCoordinates(moved, sp), vec2(1.5f, -0.25f));
}

}  // namespace
}  // namespace tessera
