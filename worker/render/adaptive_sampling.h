#pragma once
// Blocks of pixels that stop at a target error, with the same bits under
// any schedule and no bias from stopping. The unit is an 8x8 block of the
// image's grid (tiling.h's kDecisionBlock): a tile holds several, which stop
// apart, and a block that stopped is no longer rendered.
//
// After each pass of a tile, the film measures the error that pass leaves
// in each block (film.h's PassError: the pass against the passes before it,
// two independent half-films of every pixel), separately for the two
// checkerboard halves of the block's pixels.
//
// Where to stop. A block whose relMSE after n samples is e = s^2 / n (s^2
// its relative variance per sample) lowers the image's error by e / n per
// further sample. The image's mean error at a given number of samples is
// least when every block stops at the same such rate, e / n <= lambda, that
// is at n = s / sqrt(lambda): samples in proportion to s, not to s^2.
// (Stopping every block at the same error, n in proportion to s^2, gives the
// image the same mean error as rendering every block alike, by
// Cauchy-Schwarz's equality case: it only saves the blocks with no noise at
// all.) lambda, the allowance, is chosen once, when every tile has its first
// minSamples samples, as the largest at which the image's predicted error
// (each block's s^2 from its estimate then, falling as 1/n to the pass where
// it would stop, between minSamples and the cap) is within the target.
//
// Unbiased. Each half decides on the *other* half's estimate, and its
// allowance is chosen from the other halves of all blocks, so the number of
// samples in a pixel is a function of samples in other pixels only, which
// are independent of its own (every pixel has its own scramble and hash,
// sampler.h): each pixel's mean is then the mean of a number of its samples
// fixed independently of them. Stopping on a pixel's own samples would not
// be: a block stops early where its samples happened to miss a bright rare
// path, and the image would be darker on average. A half that stopped is
// still rendered while the other half of its block goes on (the other's
// decisions need its estimate) but not added to the image; every block
// renders minSamples, so the allowance's inputs exist whatever was decided.
//
// Deterministic. Every decision is taken when a tile's pass is added (or,
// at minSamples, when the last tile's is), from the film's sums and the
// rule: a pure function of the tiles' results in pass order, and of the
// blocks alone (the allowance sums them in one order), so a target-error
// image is the same bits on any number of workers, in any order, after a
// crash or restart, offline, and with any tile size of whole blocks.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "film.h"
#include "tiling.h"

namespace tessera {

struct StoppingRule {
  double targetError = 0.0;       // relMSE; 0: no target, every pass of the schedule
  // No half stops before its tile has this many samples per pixel (below it
  // the estimate misses the rare bright paths too often), and the allowance
  // is chosen from the estimates there. A power of two: a pass ends there.
  uint32_t minSamples = 16;
  // Per half: the error per sample (e / n) at which a half stops, chosen
  // from the other halves; negative until chosen (chooseAllowance).
  double allowance[2] = {-1.0, -1.0};
  bool adaptive() const { return targetError > 0.0; }
  bool allowanceChosen() const { return allowance[0] >= 0.0 && allowance[1] >= 0.0; }
};

// One block's halves.
struct BlockProgress {
  uint32_t counted[2] = {0, 0};    // passes each half holds in the image
  bool active[2] = {true, true};   // whether each half still counts passes
  // Each half's own estimate (PassError's mean) at its last counted pass;
  // negative until the second pass.
  float error[2] = {-1.0f, -1.0f};
  // Each half's estimate at the last rendered pass, counted or not: what the
  // other half's decision reads.
  float latest[2] = {-1.0f, -1.0f};
  // Rendered while either half counts; once both stopped, never again (so a
  // rendered block has every pass from the first).
  bool rendering() const { return active[0] || active[1]; }
};

// One tile's progress through the pass schedule.
struct TileProgress {
  // Made for its tile (no default: a tile without blocks would read as stopped).
  explicit TileProgress(const TileRect& tile) : blocks(decisionBlockCount(tile)) {}
  uint32_t rendered = 0;              // passes rendered and added to the film
  std::vector<BlockProgress> blocks;  // in forEachDecisionBlock's order

  // Per block, the halves the next pass adds to the image (neither: the
  // block is not rendered).
  std::vector<CountedHalves> countedNext() const;
  bool stopped() const;
};

// The task's live_blocks: bit i (of byte i / 8, least significant first)
// set where block i is rendered; empty when every block is.
std::string liveBlockMask(const TileProgress& tile);
// Whether block `index` is live in a mask (empty: all are).
inline bool blockIsLive(const std::string& mask, size_t index) {
  return mask.empty() || (index / 8 < mask.size() && ((uint8_t(mask[index / 8]) >> (index % 8)) & 1u));
}

// A half decides on the other half's estimate only if that half has this many
// pixels: a 1x1 corner block (whose other half is empty) or a thin edge strip
// would decide on a handful of values. Such a half runs to the cap, which
// costs little (they are small), and does not count in a job's stop reason.
constexpr uint32_t kMinDecisionPixels = 16;
uint32_t halfPixels(const TileRect& r, int half);
inline bool halfCanStop(const TileRect& r, int half) { return halfPixels(r, 1 - half) >= kMinDecisionPixels; }
// Whether every block that can stop did (the job stopped by the target, not the cap).
template <class RectOf>
bool everyBlockMetTheTarget(const std::vector<TileProgress>& tiles, RectOf rectOf);

// Records a pass of the tile that the film just added with countedNext()
// (one PassError per block): the counted halves take the pass, and every
// rendered half its estimate.
void recordPass(TileProgress& tile, const std::vector<PassError>& errors);
// After the pass ending at `samplesAfter` (from minSamples on, the allowance
// chosen): a half stops if the other half's estimate per sample is within
// its allowance. Both read the estimates before either changes.
void decideStops(TileProgress& tile, const TileRect& rect, uint32_t samplesAfter, const StoppingRule& rule);
// recordPass, then decideStops once the allowance is chosen.
void applyPass(TileProgress& tile, const TileRect& rect, const std::vector<PassError>& errors, uint32_t samplesAfter,
               const StoppingRule& rule);
// The index of the pass that ends at rule.minSamples (the allowance is
// chosen when every tile has it), or SIZE_MAX if the schedule has none.
size_t allowancePass(const std::vector<SampleRange>& passes, const StoppingRule& rule);

// Whether the tile still needs a pass of a schedule of `passCount`.
inline bool wantsPass(const TileProgress& t, size_t passCount) { return !t.stopped() && t.rendered < passCount; }


// The image's estimated relMSE: each half's own estimate weighted by its
// pixels; negative while a block has no estimate yet. `rectOf(i)` is tile i's
// rectangle (a vector's or a TileGrid's).
template <class RectOf>
double imageErrorEstimate(const std::vector<TileProgress>& tiles, RectOf rectOf) {
  double sum = 0.0, pixels = 0.0;
  bool unknown = false;
  for (size_t i = 0; i < tiles.size() && !unknown; ++i)
    forEachDecisionBlock(rectOf(i), [&](size_t b, const TileRect& r) {
      for (int h = 0; h < 2; ++h) {
        const uint32_t n = halfPixels(r, h);
        if (n == 0) continue;
        if (tiles[i].blocks[b].error[h] < 0.0f) unknown = true;
        sum += double(tiles[i].blocks[b].error[h]) * n;
        pixels += n;
      }
    });
  return unknown ? -1.0 : pixels > 0 ? sum / pixels : -1.0;
}

// The samples of the pass schedule at which a block is expected to stop:
// each active half's decision estimate falling as 1/n (the rate of Monte
// Carlo) until its rate e / n is within the allowance (before it is chosen:
// until e is the target), rounded up to a pass boundary; the cap without a
// target. `done`: the samples the block has.
uint32_t expectedStop(const BlockProgress& b, const TileRect& rect, uint32_t done,
                      const std::vector<SampleRange>& passes, const StoppingRule& rule);

// Samples per pixel still to come over the image (expectedStop), for the ETA.
template <class RectOf>
double remainingSamples(const std::vector<TileProgress>& tiles, RectOf rectOf, const std::vector<SampleRange>& passes,
                        const StoppingRule& rule) {
  double total = 0.0, pixels = 0.0;
  for (size_t i = 0; i < tiles.size(); ++i) {
    const TileRect tile = rectOf(i);
    pixels += double(tile.pixelCount());
    if (!wantsPass(tiles[i], passes.size())) continue;
    const uint32_t done = tiles[i].rendered ? passes[tiles[i].rendered - 1].end : 0;
    forEachDecisionBlock(tile, [&](size_t b, const TileRect& r) {
      if (!tiles[i].blocks[b].rendering()) return;
      const uint32_t until = expectedStop(tiles[i].blocks[b], r, done, passes, rule);
      if (until > done) total += double(until - done) * double(r.pixelCount());
    });
  }
  return pixels > 0 ? total / pixels : 0.0;
}

template <class RectOf>
bool everyBlockMetTheTarget(const std::vector<TileProgress>& tiles, RectOf rectOf) {
  bool met = true;
  for (size_t i = 0; i < tiles.size() && met; ++i)
    forEachDecisionBlock(rectOf(i), [&](size_t b, const TileRect& r) {
      for (int h = 0; h < 2; ++h)
        if (tiles[i].blocks[b].active[h] && halfCanStop(r, h) && halfPixels(r, h) > 0) met = false;
    });
  return met;
}

// The sample counts at which a half can stop: the ends of the passes from
// minSamples on (the last is the cap).
std::vector<uint32_t> stopPoints(const std::vector<SampleRange>& passes, uint32_t minSamples);

// Chooses rule.allowance from every block's estimates after minSamples
// (BlockProgress::latest, each tile having rendered exactly that far), so
// that the image's predicted mean error is the target, each half stopping
// at one of `stops` (stopPoints).
template <class RectOf>
void chooseAllowance(StoppingRule& rule, const std::vector<TileProgress>& tiles, RectOf rectOf,
                     const std::vector<uint32_t>& stops);
// The same from plain numbers (for tests): each entry the pixels of a half
// that can stop, and the relative variance per sample s^2 read off the other
// half; the largest lambda whose predictedError is within the target.
double predictedError(const std::vector<std::pair<double, double>>& pixelsAndVariance, double lambda,
                      const std::vector<uint32_t>& stops);
double allowanceFor(const std::vector<std::pair<double, double>>& pixelsAndVariance, double target,
                    const std::vector<uint32_t>& stops);

template <class RectOf>
void chooseAllowance(StoppingRule& rule, const std::vector<TileProgress>& tiles, RectOf rectOf,
                     const std::vector<uint32_t>& stops) {
  const double cap = stops.empty() ? 1.0 : stops.back();
  for (int h = 0; h < 2; ++h) {
    std::vector<std::pair<double, double>> halves, fixed;
    for (size_t i = 0; i < tiles.size(); ++i)
      forEachDecisionBlock(rectOf(i), [&](size_t b, const TileRect& r) {
        const double pixels = halfPixels(r, h);
        if (pixels == 0) return;
        // Half h's variance read off the other half, which decides it.
        const double variance = std::max(0.0, double(tiles[i].blocks[b].latest[1 - h])) * rule.minSamples;
        (halfCanStop(r, h) ? halves : fixed).emplace_back(pixels, variance);  // fixed: runs to the cap
      });
    // Summed in one order whatever the tiles (the same blocks in other
    // tiles, the same bits): a multiple of 8 as the tile size does not change
    // the image. allowanceFor sorts the halves itself, and their pixel counts
    // sum exactly in any order; the few fixed ones are sorted here.
    std::sort(fixed.begin(), fixed.end());
    double fixedError = 0.0, fixedPixels = 0.0;
    for (const auto& [p, v] : fixed) {
      fixedError += p * v / cap;
      fixedPixels += p;
    }
    // The halves that cannot stop take their share of the target as they are.
    double pixels = fixedPixels;
    for (const auto& [p, v] : halves) pixels += p;
    const double target = pixels > 0 ? (rule.targetError * pixels - fixedError) : 0.0;
    double stoppable = 0.0;
    for (const auto& [p, v] : halves) stoppable += p;
    rule.allowance[h] = stoppable > 0 ? allowanceFor(halves, std::max(0.0, target) / stoppable, stops) : 0.0;
  }
}

// Why a job or a render stopped.
enum class StopReason { Samples, TargetError, TimeLimit };
const char* stopReasonName(StopReason r);  // "spp" | "target_error" | "time_limit"

}  // namespace tessera
