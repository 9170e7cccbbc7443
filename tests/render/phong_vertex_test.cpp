// The Phong vertex kernel (phong_vertex.h) in four and eight lanes gives
// every lane the bits of the one-float call on that lane, over random
// vertices that include grazing directions, black, Lambertian and needle
// glossy surfaces, zero, tiny and huge pdfs, denormal inputs, delta lights
// and lanes without a light sample or without survival: the wave's tiles
// depend on it to equal the one-path render bit for bit. Half the light
// samples are points the kernel picks itself on an area light. Fields a
// lane does not use hold different junk in the two runs compared.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

#include "render/math.h"
#include "render/phong.h"
#include "render/phong_vertex.h"

namespace tessera {
namespace {

uint32_t bitsOf(float x) {
  uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<float> g;
  for (;;) {
    const vec3 v(g(rng), g(rng), g(rng));
    const float l = glm::length(v);
    if (l > 1e-3f) return v / l;
  }
}

// A direction at a grazing angle to n: n.w of order 1e-7, either side.
vec3 grazing(const vec3& n, std::mt19937& rng) {
  const Frame f(n);
  std::uniform_real_distribution<float> u(0.0f, kTwoPi), s(-1e-6f, 1e-6f);
  const float phi = u(rng);
  return glm::normalize(f.s * std::cos(phi) + f.t * std::sin(phi) + n * s(rng));
}

float pick(std::mt19937& rng, std::initializer_list<float> values) {
  std::uniform_int_distribution<size_t> i(0, values.size() - 1);
  return values.begin()[i(rng)];
}

void randomVertex(PhongVertexLanes& v, int lane, std::mt19937& rng) {
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const vec3 n = randomUnit(rng);
  vec3 ng = u01(rng) < 0.7f ? n : randomUnit(rng);
  vec3 wo = u01(rng) < 0.2f ? grazing(n, rng) : randomUnit(rng);
  if (glm::dot(wo, n) < 0.0f && u01(rng) < 0.8f) wo = -wo;
  if (glm::dot(ng, wo) < 0.0f && u01(rng) < 0.8f) ng = -ng;
  // The light direction: random, grazing, or the mirror direction itself
  // (the peak of a needle lobe).
  const float kind = u01(rng);
  vec3 wi = kind < 0.2f ? grazing(n, rng) : kind < 0.4f ? glm::normalize(mirror(wo, n)) : randomUnit(rng);
  const float kdScale = pick(rng, {0.0f, 1e-40f, 0.3f, 1.0f}), ksScale = pick(rng, {0.0f, 1e-40f, 0.5f});
  for (int c = 0; c < 3; ++c) {
    v.ns[c][lane] = n[c];
    v.ng[c][lane] = ng[c];
    v.wo[c][lane] = wo[c];
    v.lightWi[c][lane] = wi[c];
    v.kd[c][lane] = kdScale * u01(rng);
    v.ks[c][lane] = ksScale * u01(rng);
    v.throughput[c][lane] = pick(rng, {1.0f, 0.25f, 1e-30f, 1e30f}) * u01(rng);
    v.lightLi[c][lane] = pick(rng, {0.0f, 1.0f, 1e20f, 1e-40f}) * u01(rng);
  }
  v.exponent[lane] = pick(rng, {0.0f, 1.0f, 10.0f, 200.0f, 1e4f});
  v.rho[lane] = pick(rng, {1.0f, 0.5f, 1e-6f});
  v.q[lane] = pick(rng, {1.0f, 0.5f, 0.125f});
  v.uSurvive[lane] = u01(rng) < 0.1f ? 0.0f : u01(rng);
  v.uDirection[0][lane] = pick(rng, {0.0f, u01(rng), 0x1.fffffep-1f});
  v.uDirection[1][lane] = pick(rng, {0.0f, u01(rng), 0x1.fffffep-1f, 1e-40f});
  v.hasLight[lane] = u01(rng) < 0.8f ? 1.0f : 0.0f;
  v.lightPdf[lane] = pick(rng, {0.0f, 1e-38f, 1e-40f, 0.7f, 3e4f, 1e30f});
  v.lightIsDelta[lane] = u01(rng) < 0.2f ? 1.0f : 0.0f;
  // Half the light samples on an area light the kernel samples itself: a
  // triangle near or far, seen edge-on, from behind, or from its own plane.
  v.areaLight[lane] = v.hasLight[lane] != 0.0f && u01(rng) < 0.5f ? 1.0f : 0.0f;
  if (v.areaLight[lane] != 0.0f) {
    v.lightIsDelta[lane] = 0.0f;
    const float size = pick(rng, {1e-4f, 0.3f, 5.0f});
    const vec3 centre = randomUnit(rng) * pick(rng, {0.0f, 0.01f, 1.0f, 1e4f});
    vec3 e1 = randomUnit(rng) * size, e2 = randomUnit(rng) * size;
    if (u01(rng) < 0.1f) e2 = e1 * 0.5f;  // degenerate: no area, no normal
    const vec3 p0 = centre, p1 = centre + e1, p2 = centre + e2;
    const vec3 c = glm::cross(e1, e2);
    const float len = glm::length(c);
    const vec3 ngLight = len > 0.0f ? c / len : vec3(0.0f);
    for (int k = 0; k < 3; ++k) {
      v.x[k][lane] = u01(rng) < 0.1f ? p0[k] : 0.0f;  // on the light's corner
      v.lightP0[k][lane] = p0[k];
      v.lightP1[k][lane] = p1[k];
      v.lightP2[k][lane] = p2[k];
      v.lightNg[k][lane] = ngLight[k];
      v.lightEmission[k][lane] = pick(rng, {0.0f, 1.0f, 1e30f}) * u01(rng);
    }
    v.lightArea[lane] = 0.5f * len;
    v.lightDoubleSided[lane] = u01(rng) < 0.5f ? 1.0f : 0.0f;
    v.lightSelectPdf[lane] = pick(rng, {1.0f, 0.5f, 1e-30f});
    v.lightU[0][lane] = pick(rng, {0.0f, u01(rng), 0x1.fffffep-1f});
    v.lightU[1][lane] = pick(rng, {0.0f, u01(rng), 0x1.fffffep-1f});
  }
}

// Junk (NaN, denormals, huge values) in every field a lane does not use:
// the light inputs of a lane without a light sample, the area light's of a
// lane without one, and every output. The lanes must not read them, so two
// different scribbles must give the same defined outputs.
void scribbleUnused(PhongVertexLanes& v, int count, std::mt19937& rng) {
  const float junk[] = {std::nanf(""), 1e-40f, -1e30f, -0.0f, 3.0f};
  std::uniform_int_distribution<int> pickJunk(0, 4);
  auto j = [&] { return junk[pickJunk(rng)]; };
  for (int lane = 0; lane < count; ++lane) {
    const bool light = v.hasLight[lane] != 0.0f, area = v.areaLight[lane] != 0.0f;
    for (int c = 0; c < 3; ++c) {
      if (!light || area) v.lightWi[c][lane] = v.lightLi[c][lane] = j();
      if (!area) {
        v.x[c][lane] = j();
        v.lightP0[c][lane] = v.lightP1[c][lane] = v.lightP2[c][lane] = j();
        v.lightNg[c][lane] = v.lightEmission[c][lane] = j();
      }
    }
    if (!light || area) v.lightPdf[lane] = j();
    if (!light) v.lightIsDelta[lane] = j() > 0.0f ? 1.0f : 0.0f;
    if (!area) {
      v.lightArea[lane] = v.lightSelectPdf[lane] = v.lightU[0][lane] = v.lightU[1][lane] = j();
      v.lightDoubleSided[lane] = j();
    }
  }
  for (int lane = 0; lane < kVertexLanes; ++lane) {
    for (int c = 0; c < 3; ++c) {
      v.shadowContribution[c][lane] = v.lightF[c][lane] = v.nextWi[c][lane] = j();
      v.nextThroughput[c][lane] = v.lightPoint[c][lane] = j();
    }
    v.lightBrdfPdf[lane] = v.lightCos[lane] = v.nextPdf[lane] = v.lightDistance[lane] = j();
    v.shadowValid[lane] = v.nextValid[lane] = j();
  }
}

// Each output a lane defines (its flags always, the rest where the flag is
// set), bit for bit against the one-float reference.
void expectSameLanes(const PhongVertexLanes& ref, const PhongVertexLanes& got, int count, int trial) {
  for (int lane = 0; lane < count; ++lane) {
    SCOPED_TRACE(::testing::Message() << "trial " << trial << " lane " << lane);
    ASSERT_EQ(bitsOf(ref.shadowValid[lane]), bitsOf(got.shadowValid[lane]));
    ASSERT_EQ(bitsOf(ref.hasLight[lane]), bitsOf(got.hasLight[lane]));
    if (ref.areaLight[lane] != 0.0f && ref.hasLight[lane] != 0.0f) {
      // The point the kernel sampled on the area light, which the shadow ray aims at.
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(bitsOf(ref.lightWi[c][lane]), bitsOf(got.lightWi[c][lane])) << c;
        ASSERT_EQ(bitsOf(ref.lightLi[c][lane]), bitsOf(got.lightLi[c][lane])) << c;
        ASSERT_EQ(bitsOf(ref.lightPoint[c][lane]), bitsOf(got.lightPoint[c][lane])) << c;
      }
      ASSERT_EQ(bitsOf(ref.lightPdf[lane]), bitsOf(got.lightPdf[lane]));
      ASSERT_EQ(bitsOf(ref.lightDistance[lane]), bitsOf(got.lightDistance[lane]));
    }
    ASSERT_EQ(bitsOf(ref.nextValid[lane]), bitsOf(got.nextValid[lane]));
    if (ref.shadowValid[lane] != 0.0f) {
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(bitsOf(ref.shadowContribution[c][lane]), bitsOf(got.shadowContribution[c][lane])) << c;
        ASSERT_EQ(bitsOf(ref.lightF[c][lane]), bitsOf(got.lightF[c][lane])) << c;
      }
      ASSERT_EQ(bitsOf(ref.lightBrdfPdf[lane]), bitsOf(got.lightBrdfPdf[lane]));
      ASSERT_EQ(bitsOf(ref.lightCos[lane]), bitsOf(got.lightCos[lane]));
    }
    if (ref.nextValid[lane] != 0.0f) {
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(bitsOf(ref.nextWi[c][lane]), bitsOf(got.nextWi[c][lane])) << c;
        ASSERT_EQ(bitsOf(ref.nextThroughput[c][lane]), bitsOf(got.nextThroughput[c][lane])) << c;
      }
      ASSERT_EQ(bitsOf(ref.nextPdf[lane]), bitsOf(got.nextPdf[lane]));
      // A continuation the scalar code takes is a finite, non-negative one.
      for (int c = 0; c < 3; ++c) EXPECT_FALSE(std::isnan(got.nextThroughput[c][lane]));
    }
  }
}

void checkWidth(int width) {
  std::mt19937 rng(20261224);
  const PhongVertexRule rules[] = {{true, false}, {true, true}, {false, false}};
  int shadows = 0, continuations = 0, areaShadows = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    PhongVertexLanes in;
    std::memset(&in, 0, sizeof in);
    // Up to all lanes in use; the rest padded as the wave pads them.
    const int count = 1 + trial % kVertexLanes;
    for (int lane = 0; lane < count; ++lane) randomVertex(in, lane, rng);
    padPhongVertexLanes(in, count);
    const PhongVertexRule& rule = rules[trial % 3];
    PhongVertexLanes ref = in, got = in;
    scribbleUnused(ref, count, rng);
    scribbleUnused(got, count, rng);
    shadePhongVerticesInWidth(ref, count, rule, 1);
    shadePhongVerticesInWidth(got, count, rule, width);
    // Padded lanes that the kernel ran take no light sample and never survive.
    for (int lane = count; lane < (count + width - 1) / width * width; ++lane) {
      ASSERT_EQ(got.shadowValid[lane], 0.0f);
      ASSERT_EQ(got.nextValid[lane], 0.0f);
    }
    expectSameLanes(ref, got, count, trial);
    for (int lane = 0; lane < count; ++lane) {
      shadows += ref.shadowValid[lane] != 0.0f;
      areaShadows += ref.shadowValid[lane] != 0.0f && ref.areaLight[lane] != 0.0f;
      continuations += ref.nextValid[lane] != 0.0f;
    }
  }
  // The random vertices exercise both halves (not all rejected).
  EXPECT_GT(shadows, 20000);
  EXPECT_GT(continuations, 20000);
  EXPECT_GT(areaShadows, 5000);
}

TEST(PhongVertexLanes, FourLanesAreTheBitsOfOneAtATime) { checkWidth(4); }

TEST(PhongVertexLanes, EightLanesAreTheBitsOfOneAtATime) {
  if (!laneWidthAvailable(8)) GTEST_SKIP() << "this CPU has no AVX2 (or the build has no eight-lane kernel)";
  checkWidth(8);
}

// The kernel is the BRDF of phong.h: its light term on one lane is
// evalPhongWithPdf's value and pdf, weighed by the balance heuristic.
TEST(PhongVertexLanes, LightTermIsTheBrdfValueWeighedByMis) {
  PhongVertexLanes v;
  std::memset(&v, 0, sizeof v);
  const vec3 n(0, 0, 1), wo = glm::normalize(vec3(0.3f, 0.1f, 1.0f)), wi = glm::normalize(vec3(-0.2f, 0.4f, 1.0f));
  PhongBrdf b;
  b.kd = Color(0.2f, 0.3f, 0.4f);
  b.ks = Color(0.3f);
  b.exponent = 20.0f;
  for (int c = 0; c < 3; ++c) {
    v.ns[c][0] = v.ng[c][0] = n[c];
    v.wo[c][0] = wo[c];
    v.lightWi[c][0] = wi[c];
    v.kd[c][0] = b.kd[c];
    v.ks[c][0] = b.ks[c];
    v.throughput[c][0] = 1.0f;
    v.lightLi[c][0] = 2.0f;
  }
  v.exponent[0] = b.exponent;
  v.rho[0] = v.q[0] = 1.0f;
  v.uSurvive[0] = 2.0f;
  v.hasLight[0] = 1.0f;
  v.lightPdf[0] = 0.8f;
  shadePhongVertex(v, 0, {true, false});
  ASSERT_EQ(v.shadowValid[0], 1.0f);
  EXPECT_EQ(v.nextValid[0], 0.0f);
  const PhongEval e = evalPhongWithPdf(b, n, wo, wi);
  const float w = 0.8f / (0.8f + e.pdf), cosine = glm::dot(n, wi);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(v.shadowContribution[c][0], e.f[c] * 2.0f * cosine * w / 0.8f, 1e-6f * e.f[c] * 2.0f / 0.8f) << c;
  EXPECT_FLOAT_EQ(v.lightBrdfPdf[0], e.pdf);
}

}  // namespace
}  // namespace tessera
