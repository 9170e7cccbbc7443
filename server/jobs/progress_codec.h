#pragma once
// A job's tile progress (adaptive_sampling.h) in its checkpoint: the
// passes each tile rendered, and seven words per decision block, the blocks
// of every tile in order: the passes each half counts, which halves still
// count, each half's own and latest estimates (float bits).
#include <cstdint>
#include <optional>
#include <vector>

#include "render/adaptive_sampling.h"
#include "tile_grid.h"

namespace tessera {

constexpr size_t kBlockProgressWords = 7;

std::vector<uint32_t> encodeBlockProgress(const std::vector<TileProgress>& tiles);

// The progress a checkpoint holds for a job of `tiles` and `passCount`
// passes. `words`: encodeBlockProgress's, or empty for a checkpoint from
// before target-error jobs, whose every half counts every rendered pass.
// Throws std::runtime_error naming what does not hold together.
std::vector<TileProgress> decodeBlockProgress(const std::vector<uint32_t>& rendered, const std::vector<uint32_t>& words,
                                              const TileGrid& tiles, size_t passCount, bool adaptive);

}  // namespace tessera
