#include "progress_codec.h"

#include <cstring>
#include <stdexcept>

namespace tessera {

namespace {
uint32_t bitsOf(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
float floatOf(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
}  // namespace

std::vector<uint32_t> encodeBlockProgress(const std::vector<TileProgress>& tiles) {
  std::vector<uint32_t> words;
  for (const TileProgress& t : tiles)
    for (const BlockProgress& b : t.blocks) {
      const uint32_t active = (b.active[0] ? 1u : 0u) | (b.active[1] ? 2u : 0u);
      for (uint32_t w : {b.counted[0], b.counted[1], active, bitsOf(b.error[0]), bitsOf(b.error[1]), bitsOf(b.latest[0]),
                         bitsOf(b.latest[1])})
        words.push_back(w);
    }
  return words;
}

namespace {
// One block's seven words (encodeBlockProgress's order), checked.
BlockProgress decodeBlock(const uint32_t* w, uint32_t rendered, bool adaptive) {
  BlockProgress b;
  b.counted[0] = w[0];
  b.counted[1] = w[1];
  if (w[2] > 3u) throw std::runtime_error("checkpoint's tile progress does not hold together");
  b.active[0] = (w[2] & 1u) != 0;
  b.active[1] = (w[2] & 2u) != 0;
  b.error[0] = floatOf(w[3]);
  b.error[1] = floatOf(w[4]);
  b.latest[0] = floatOf(w[5]);
  b.latest[1] = floatOf(w[6]);
  // Only a target-error job's halves stop, and a half that counts has every rendered pass.
  for (int h = 0; h < 2; ++h)
    if (b.counted[h] > rendered || (!b.active[h] && !adaptive) || (b.active[h] && b.counted[h] != rendered))
      throw std::runtime_error("checkpoint's tile progress does not hold together");
  return b;
}
}  // namespace

std::vector<TileProgress> decodeTileProgressBeforeBlocks(const std::vector<uint32_t>& rendered,
                                                         const std::vector<uint32_t>& words, const TileGrid& tiles,
                                                         size_t passCount, bool adaptive) {
  if (rendered.size() != tiles.count() || words.size() != tiles.count() * kTileProgressWordsBeforeBlocks)
    throw std::runtime_error("checkpoint does not match the tiles");
  std::vector<TileProgress> progress;
  progress.reserve(tiles.count());
  for (uint32_t i = 0; i < tiles.count(); ++i) {
    const uint32_t* w = &words[size_t(i) * kTileProgressWordsBeforeBlocks];
    TileProgress& t = progress.emplace_back(tiles.rect(i));
    t.rendered = rendered[i];
    if (w[0] != t.rendered || t.rendered > passCount) throw std::runtime_error("checkpoint does not match the passes");
    const BlockProgress block = decodeBlock(w + 1, t.rendered, adaptive);
    for (BlockProgress& b : t.blocks) b = block;
  }
  return progress;
}

std::vector<SampleRange> passesFromEnds(const std::vector<uint32_t>& ends, uint32_t spp) {
  if (ends.empty() || ends.size() > 64) throw std::runtime_error("checkpoint's passes do not end at the job's spp");
  std::vector<SampleRange> passes;
  uint32_t done = 0;
  for (size_t i = 0; i < ends.size(); ++i) {
    if (ends[i] <= done) throw std::runtime_error("checkpoint's passes do not follow each other");
    const uint32_t n = ends[i] - done;
    const bool last = i + 1 == ends.size();
    if (!last && ((n & (n - 1)) != 0 || done % n != 0))
      throw std::runtime_error("checkpoint's passes are not aligned blocks of samples");
    passes.push_back({done, ends[i]});
    done = ends[i];
  }
  if (done != spp) throw std::runtime_error("checkpoint's passes do not end at the job's spp");
  return passes;
}

std::vector<TileProgress> decodeBlockProgress(const std::vector<uint32_t>& rendered, const std::vector<uint32_t>& words,
                                              const TileGrid& tiles, size_t passCount, bool adaptive) {
  if (rendered.size() != tiles.count()) throw std::runtime_error("checkpoint does not match the tiles");
  std::vector<TileProgress> progress;
  progress.reserve(tiles.count());
  size_t at = 0;
  for (uint32_t i = 0; i < tiles.count(); ++i) {
    TileProgress& t = progress.emplace_back(tiles.rect(i));
    t.rendered = rendered[i];
    if (t.rendered > passCount) throw std::runtime_error("checkpoint does not match the passes");
    for (BlockProgress& b : t.blocks) {
      if (words.empty()) {  // from before target-error jobs
        b.counted[0] = b.counted[1] = t.rendered;
        continue;
      }
      if (words.size() - at < kBlockProgressWords) throw std::runtime_error("checkpoint does not match the tiles' blocks");
      b = decodeBlock(&words[at], t.rendered, adaptive);
      at += kBlockProgressWords;
    }
  }
  if (at != words.size()) throw std::runtime_error("checkpoint does not match the tiles' blocks");
  return progress;
}

}  // namespace tessera
