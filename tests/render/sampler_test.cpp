// The Sobol sampler's promise: in every pixel, the first 2^m samples of each
// of its first kSobolPairs dimension pairs form a (0, m, 2)-net, i.e. every
// elementary box [a/2^i, (a+1)/2^i) x [b/2^j, (b+1)/2^j) with i + j = m holds
// exactly one point. Owen scrambling and the per-pixel shuffle must keep that
// (a wrong scramble, a shuffle that is not a bijection of each 2^m-block, or
// a pair drawn twice from one dimension breaks it). Beyond the Sobol pairs
// the values are hashed and must not be stratified: the same count test finds
// empty boxes there, as i.i.d. points leave about 1/e of them empty.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "render/sampler.h"

using namespace tessera;

namespace {

vec2 pairOf(SamplerKind kind, uint64_t seed, uint32_t pixel, uint32_t sample, uint32_t pairIndex) {
  const PixelSampler px(kind, seed, pixel);
  Sampler s(px, sample);
  vec2 v(0.0f);
  for (uint32_t p = 0; p <= pairIndex; ++p) v = s.get2D();
  return v;
}

// Number of elementary boxes of shape 2^i x 2^(m-i) that do not hold exactly one point.
int boxesOffByOne(const std::vector<vec2>& points, int m) {
  int bad = 0;
  for (int i = 0; i <= m; ++i) {
    const uint32_t nx = 1u << i, ny = 1u << (m - i);
    std::vector<int> count(size_t(nx) * ny, 0);
    for (const vec2& p : points) {
      const uint32_t cx = uint32_t(p.x * float(nx)), cy = uint32_t(p.y * float(ny));
      ++count[size_t(cy) * nx + cx];
    }
    for (int c : count) bad += c != 1;
  }
  return bad;
}

}  // namespace

TEST(SobolSampler, EveryPairIsANetInEveryPixel) {
  const int m = 8;  // 256 samples
  for (uint32_t pixel : {0u, 1u, 77u, 65535u})
    for (uint32_t pair = 0; pair < kSobolPairs; ++pair) {
      std::vector<vec2> pts;
      for (uint32_t s = 0; s < (1u << m); ++s) pts.push_back(pairOf(SamplerKind::Sobol, 7, pixel, s, pair));
      EXPECT_EQ(boxesOffByOne(pts, m), 0) << "pixel " << pixel << " pair " << pair;
      // Every power-of-two prefix too: a progressive pass ends on one.
      for (int k = 1; k < m; ++k) {
        const std::vector<vec2> prefix(pts.begin(), pts.begin() + (1 << k));
        EXPECT_EQ(boxesOffByOne(prefix, k), 0) << "pixel " << pixel << " pair " << pair << " first " << (1 << k);
      }
    }
}

TEST(SobolSampler, SecondBlockIsANetToo) {
  // Samples 256..511 (a later pass) are a net of their own.
  const int m = 8;
  for (uint32_t pair = 0; pair < kSobolPairs; ++pair) {
    std::vector<vec2> pts;
    for (uint32_t s = 256; s < 512; ++s) pts.push_back(pairOf(SamplerKind::Sobol, 3, 12, s, pair));
    EXPECT_EQ(boxesOffByOne(pts, m), 0) << "pair " << pair;
  }
}

TEST(SobolSampler, AMillionSamplesAreStillANet) {
  // Column k of the second dimension's generator matrix only shows in prefixes
  // of more than 2^k samples: 2^20 samples check the first 20 columns (a
  // wrong column would leave boxes empty and others doubled).
  const int m = 20;
  for (uint32_t pair : {0u, 1u, kSobolPairs - 1}) {
    std::vector<vec2> pts;
    pts.reserve(1u << m);
    const PixelSampler px(SamplerKind::Sobol, 11, 4321);
    for (uint32_t s = 0; s < (1u << m); ++s) {
      Sampler sampler(px, s);
      vec2 v(0.0f);
      for (uint32_t p = 0; p <= pair; ++p) v = sampler.get2D();
      pts.push_back(v);
    }
    EXPECT_EQ(boxesOffByOne(pts, m), 0) << "pair " << pair;
  }
}

TEST(SobolSampler, ValuesAreTheOnesImagesWereRenderedWith) {
  // The values themselves, as the sampler gave them when the scrambles were
  // moved into vector code (and before): a change anywhere in the arithmetic
  // changes every image, even where it keeps every net a net (a wrong high
  // column of the generator matrix, say). Sample indices with high bits set
  // reach the columns the net tests cannot.
  struct Golden {
    SamplerKind kind;
    uint64_t seed;
    uint32_t pixel, sample, dimension;
    float value;
  };
  const Golden golden[] = {
      {SamplerKind::Sobol, 0ull, 0u, 0x00000000u, 0u, 0x1.a26d84p-1},
      {SamplerKind::Sobol, 0ull, 0u, 0x00000001u, 1u, 0x1.eb3812p-1},
      {SamplerKind::Sobol, 7ull, 12345u, 0x0000004du, 4u, 0x1.c9c1c2p-1},
      {SamplerKind::Sobol, 7ull, 12345u, 0x00100003u, 9u, 0x1.2c2dep-2},
      {SamplerKind::Sobol, 42ull, 999u, 0x80000001u, 3u, 0x1.68234p-6},
      {SamplerKind::Sobol, 42ull, 999u, 0xfffffffeu, 18u, 0x1.40ca52p-1},
      {SamplerKind::Sobol, 3ull, 65535u, 0x12345678u, 19u, 0x1.3a01c4p-2},
      {SamplerKind::Sobol, 3ull, 65535u, 0x12345678u, 20u, 0x1.2674e8p-1},
      {SamplerKind::Independent, 5ull, 1u, 0x00000002u, 3u, 0x1.dce8f4p-1},
      {SamplerKind::Independent, 5ull, 1u, 0xdeadbeefu, 40u, 0x1.b7f318p-1},
  };
  for (const Golden& g : golden)
    EXPECT_EQ(Sampler::value(g.kind, g.seed, g.pixel, g.sample, g.dimension), g.value)
        << "seed " << g.seed << " pixel " << g.pixel << " sample " << g.sample << " dimension " << g.dimension;
}

TEST(SobolSampler, HashedPairsAndTheIndependentSamplerAreNotStratified) {
  // 256 i.i.d. points in 256 boxes leave ~162 per shape without exactly one
  // point (1 - 1/e of them); a net none.
  const int m = 8;
  for (SamplerKind kind : {SamplerKind::Sobol, SamplerKind::Independent}) {
    const uint32_t pair = kind == SamplerKind::Sobol ? kSobolPairs : 0;
    std::vector<vec2> pts;
    for (uint32_t s = 0; s < (1u << m); ++s) pts.push_back(pairOf(kind, 7, 5, s, pair));
    EXPECT_GT(boxesOffByOne(pts, m), 9 * 60) << (kind == SamplerKind::Sobol ? "hashed pair" : "independent");
  }
}

TEST(SobolSampler, PixelsAreDecorrelated) {
  // The same sample index in two pixels gives different points in each pair.
  for (uint32_t pair = 0; pair < kSobolPairs + 2; ++pair) {
    int same = 0;
    for (uint32_t s = 0; s < 64; ++s)
      same += pairOf(SamplerKind::Sobol, 7, 10, s, pair) == pairOf(SamplerKind::Sobol, 7, 11, s, pair);
    EXPECT_EQ(same, 0) << "pair " << pair;
  }
}

TEST(SobolSampler, ValueIsThePureFunctionTheSamplerWalks) {
  for (SamplerKind kind : {SamplerKind::Sobol, SamplerKind::Independent}) {
    const PixelSampler px(kind, 99, 1234);
    Sampler s(px, 17);
    for (uint32_t d = 0; d < 2 * (kSobolPairs + 3); d += 2) {
      const vec2 v = s.get2D();
      EXPECT_EQ(v.x, Sampler::value(kind, 99, 1234, 17, d));
      EXPECT_EQ(v.y, Sampler::value(kind, 99, 1234, 17, d + 1));
    }
  }
}

TEST(SobolSampler, PairsComputedAheadAreThePairsDrawnOneByOne) {
  // computeAhead scrambles many samples' pairs together (eight lanes at a
  // time in AVX2 registers where the CPU has them): every value must be the
  // bits get2D computes alone. Samplers at different depths, one mid-pair
  // (an odd dimension), pairs past the Sobol ones, group sizes that are not
  // multiples of eight and groups wider than one batch of lanes.
  for (SamplerKind kind : {SamplerKind::Sobol, SamplerKind::Independent}) {
    for (int groupSize : {1, 7, 8, 13, 30}) {
      for (uint32_t round = 0; round < kSobolPairs + 2; ++round) {
        std::vector<PixelSampler> pixels;
        for (int i = 0; i < groupSize; ++i) pixels.emplace_back(kind, 5, uint32_t(1000 + 37 * i));
        std::vector<Sampler> ahead, alone;
        std::vector<Sampler*> group;
        for (int i = 0; i < groupSize; ++i) {
          const uint32_t sample = uint32_t(3 * i + 1) * 0x9e3779b9u;
          ahead.emplace_back(pixels[size_t(i)], sample);
          alone.emplace_back(pixels[size_t(i)], sample);
        }
        for (int i = 0; i < groupSize; ++i) {
          // Sampler i has drawn round + i % 3 pairs; every fifth also one single value.
          for (uint32_t p = 0; p < round + uint32_t(i % 3); ++p) ahead[size_t(i)].get2D(), alone[size_t(i)].get2D();
          if (i % 5 == 4) ahead[size_t(i)].get1D(), alone[size_t(i)].get1D();
          group.push_back(&ahead[size_t(i)]);
        }
        Sampler::computeAhead(group.data(), groupSize, Sampler::kAheadPairs);
        for (int i = 0; i < groupSize; ++i)
          for (uint32_t p = 0; p < Sampler::kAheadPairs + 1; ++p) {  // one past what was computed ahead
            const vec2 a = ahead[size_t(i)].get2D(), b = alone[size_t(i)].get2D();
            ASSERT_EQ(a.x, b.x) << "group " << groupSize << " round " << round << " sampler " << i << " pair " << p;
            ASSERT_EQ(a.y, b.y) << "group " << groupSize << " round " << round << " sampler " << i << " pair " << p;
          }
      }
    }
  }
}

TEST(SobolSampler, PairsOfOneSampleAreUncorrelated) {
  // Every coordinate of every pair (the Sobol ones and the first hashed ones)
  // against every coordinate of every other pair, over N samples of a pixel:
  // for independent uniforms the correlation coefficient has standard
  // deviation 1/sqrt(N); 5 of those bound all 1,000-odd checks (two-sided
  // 5.7e-7 each). Pairs drawn from one seed would correlate fully.
  const uint32_t n = 4096, pairs = kSobolPairs + 2;
  const double bound = 5.0 / std::sqrt(double(n));
  for (uint32_t pixel : {3u, 4000u}) {
    std::vector<std::vector<double>> coord(2 * pairs, std::vector<double>(n));
    const PixelSampler px(SamplerKind::Sobol, 11, pixel);
    for (uint32_t s = 0; s < n; ++s) {
      Sampler sampler(px, s);
      for (uint32_t p = 0; p < pairs; ++p) {
        const vec2 v = sampler.get2D();
        coord[2 * p][s] = v.x;
        coord[2 * p + 1][s] = v.y;
      }
    }
    auto correlation = [&](const std::vector<double>& a, const std::vector<double>& b) {
      double ma = 0, mb = 0;
      for (uint32_t i = 0; i < n; ++i) ma += a[i] / n, mb += b[i] / n;
      double sab = 0, saa = 0, sbb = 0;
      for (uint32_t i = 0; i < n; ++i) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
      }
      return sab / std::sqrt(saa * sbb);
    };
    for (uint32_t i = 0; i < 2 * pairs; ++i)
      for (uint32_t j = i + 1; j < 2 * pairs; ++j)
        EXPECT_LT(std::abs(correlation(coord[i], coord[j])), bound)
            << "pixel " << pixel << ": dimension " << i << " against " << j;
  }
}
