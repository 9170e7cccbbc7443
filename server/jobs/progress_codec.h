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

// A checkpoint from before per-block decisions (and the finer schedule):
// eight words per tile (its passes, then as a block's seven), which every
// block of the tile takes: the same image, estimate and samples as that
// version's, and the job goes on deciding per block from there.
constexpr size_t kTileProgressWordsBeforeBlocks = 8;
std::vector<TileProgress> decodeTileProgressBeforeBlocks(const std::vector<uint32_t>& rendered,
                                                         const std::vector<uint32_t>& words, const TileGrid& tiles,
                                                         size_t passCount, bool adaptive);

// The passes a checkpoint's pass ends describe: each a power-of-two count
// of samples aligned to it but the last, ending at spp. Throws
// std::runtime_error otherwise.
std::vector<SampleRange> passesFromEnds(const std::vector<uint32_t>& ends, uint32_t spp);

}  // namespace tessera
