#pragma once
// How an image is cut into work: tiles of the image plane and progressive
// passes of samples. Shared by the renderer (which renders a tile over a
// sample range) and the scheduler (which hands those out as tasks).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "counters.h"

namespace tessera {

struct TileRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // half-open [x0, x1) x [y0, y1)
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  size_t pixelCount() const { return size_t(width()) * size_t(height()); }
};

// The blocks of `block` x `block` pixels of the image's grid that cover a
// tile, clipped to it, in row-major order: fn(index, rect) for each.
template <class Fn>
void forEachImageBlock(const TileRect& tile, int block, Fn&& fn) {
  size_t index = 0;
  for (int y = tile.y0; y < tile.y1; y = (y / block + 1) * block)
    for (int x = tile.x0; x < tile.x1; x = (x / block + 1) * block)
      fn(index++, TileRect{x, y, std::min(tile.x1, (x / block + 1) * block), std::min(tile.y1, (y / block + 1) * block)});
}
std::vector<TileRect> imageBlocks(const TileRect& tile, int block);
size_t imageBlockCount(const TileRect& tile, int block);

// A target-error job's decisions (adaptive_sampling.h) and every job's
// error estimate (film.h's PassError) are per block of kDecisionBlock^2
// pixels of the image's grid, clipped to the tile: a tile's blocks stop
// apart, and a block whose halves both stopped is no longer rendered (the
// task's live_blocks). Small enough to follow where the error is, large
// enough (32 pixels a half) for the estimate. The same blocks as the
// technique allocation's (technique_allocation.h).
constexpr int kDecisionBlock = 8;
template <class Fn>
void forEachDecisionBlock(const TileRect& tile, Fn&& fn) {
  forEachImageBlock(tile, kDecisionBlock, fn);
}
inline size_t decisionBlockCount(const TileRect& tile) { return imageBlockCount(tile, kDecisionBlock); }

struct SampleRange {
  uint32_t begin = 0, end = 0;  // sample indices [begin, end)
  uint32_t count() const { return end - begin; }
};

struct TileResult {
  TileRect rect;
  SampleRange samples;
  std::vector<double> sum, sumSquares;  // 3 per pixel, row-major within the tile
  uint64_t nonFinite = 0;               // samples dropped because they were NaN or Inf
  PathCounters counters;
};

// How the passes grow. Doubling: 1, 1, 2, 4, 8, ... samples per pixel.
// Fine, for target-error jobs, which stop a tile at a pass end: the same to
// 16 samples, then each size twice (8, 8, 16, 16, 32, ...: ends 24, 32, 48,
// 64, 96, ...), so that a block stops at most 1.5x past the samples it needs,
// not 2x. Either way every pass is a power-of-two block of sample indices
// aligned to its size: a whole Sobol net.
enum class PassGrowth { Doubling, Fine };
// Progressive passes (the last one cut to reach spp): a whole-image preview
// exists after the first sample.
std::vector<SampleRange> passSchedule(uint32_t spp, PassGrowth growth = PassGrowth::Doubling);
std::vector<TileRect> tileGrid(int width, int height, int tileSize);

}  // namespace tessera
