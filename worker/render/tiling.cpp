#include "tiling.h"

#include <algorithm>

namespace tessera {

std::vector<SampleRange> passSchedule(uint32_t spp, PassGrowth growth) {
  constexpr uint32_t kFineFrom = 16;
  std::vector<SampleRange> passes;
  uint32_t done = 0, size = 1;
  while (done < spp) {
    const uint32_t n = std::min(size, spp - done);
    passes.push_back({done, done + n});
    done += n;
    if (done == 1) continue;  // 1, 1, 2, 4, ...
    if (growth == PassGrowth::Fine && done >= kFineFrom) {
      // The largest power of two within half of what is done: 8 after 16
      // and 24, 16 after 32 and 48. It divides `done`, so passes stay aligned.
      size = 1;
      while (size <= done / 4) size *= 2;
    } else {
      size = size <= (1u << 30) ? size * 2 : size;
    }
  }
  return passes;
}

std::vector<TileRect> imageBlocks(const TileRect& tile, int block) {
  std::vector<TileRect> blocks;
  forEachImageBlock(tile, block, [&](size_t, const TileRect& r) { blocks.push_back(r); });
  return blocks;
}

size_t imageBlockCount(const TileRect& tile, int block) {
  if (tile.x1 <= tile.x0 || tile.y1 <= tile.y0) return 0;
  const size_t columns = size_t((tile.x1 - 1) / block - tile.x0 / block + 1);
  const size_t rows = size_t((tile.y1 - 1) / block - tile.y0 / block + 1);
  return columns * rows;
}

std::vector<TileRect> tileGrid(int width, int height, int tileSize) {
  std::vector<TileRect> tiles;
  tileSize = std::max(tileSize, 1);
  for (int y = 0; y < height; y += tileSize)
    for (int x = 0; x < width; x += tileSize)
      tiles.push_back({x, y, std::min(x + tileSize, width), std::min(y + tileSize, height)});
  return tiles;
}

}  // namespace tessera
