#pragma once
// A job's tiles as arithmetic: index -> rectangle, row-major, the last column
// and row cut at the image's edge. The same rectangles in the same order as
// tileGrid() (worker/render/tiling.h) without holding them, so that a queued
// 8192x8192 job costs a few bytes here instead of a megabyte of rectangles.
#include <algorithm>
#include <cstdint>

#include "render/tiling.h"

namespace tessera {

struct TileGrid {
  int width = 0, height = 0, size = 1;

  TileGrid() = default;
  TileGrid(int w, int h, int tileSize) : width(w), height(h), size(std::max(tileSize, 1)) {}

  uint32_t columns() const { return uint32_t((width + size - 1) / size); }
  uint32_t rows() const { return uint32_t((height + size - 1) / size); }
  size_t count() const { return size_t(columns()) * rows(); }
  // index < count()
  TileRect rect(uint32_t index) const {
    const int x = int(index % columns()) * size, y = int(index / columns()) * size;
    return {x, y, std::min(x + size, width), std::min(y + size, height)};
  }
};

}  // namespace tessera
