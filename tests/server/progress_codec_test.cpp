// A checkpoint's block progress (server/jobs/progress_codec.h): what is
// written reads back, and a file that does not hold together is refused
// with a reason rather than resumed.
#include <gtest/gtest.h>

#include <stdexcept>

#include "jobs/progress_codec.h"

namespace tessera {
namespace {

// 20x20 in 16-pixel tiles: tiles of 2x2, 1x2, 2x1 and 1x1 blocks (8x8, clipped).
const TileGrid kGrid(20, 20, 16);

std::vector<TileProgress> someProgress() {
  std::vector<TileProgress> tiles;
  for (uint32_t i = 0; i < kGrid.count(); ++i) tiles.emplace_back(kGrid.rect(i));
  for (TileProgress& t : tiles) {
    t.rendered = 7;
    for (BlockProgress& b : t.blocks) b.counted[0] = b.counted[1] = 7;
  }
  BlockProgress& b = tiles[0].blocks[3];
  b.active[1] = false;
  b.counted[1] = 5;
  b.error[0] = 1.5e-3f;
  b.error[1] = 2.5e-3f;
  b.latest[0] = 1e-3f;
  b.latest[1] = 3e-4f;
  return tiles;
}

std::vector<uint32_t> renderedOf(const std::vector<TileProgress>& tiles) {
  std::vector<uint32_t> r;
  for (const TileProgress& t : tiles) r.push_back(t.rendered);
  return r;
}

TEST(BlockProgressCodec, ReadsBackWhatItWrote) {
  const std::vector<TileProgress> tiles = someProgress();
  ASSERT_EQ(tiles[0].blocks.size(), 4u);
  ASSERT_EQ(tiles[3].blocks.size(), 1u);
  const std::vector<uint32_t> words = encodeBlockProgress(tiles);
  EXPECT_EQ(words.size(), (4 + 2 + 2 + 1) * kBlockProgressWords);
  const std::vector<TileProgress> back = decodeBlockProgress(renderedOf(tiles), words, kGrid, 9, true);
  ASSERT_EQ(back.size(), tiles.size());
  for (size_t i = 0; i < tiles.size(); ++i) {
    EXPECT_EQ(back[i].rendered, tiles[i].rendered);
    EXPECT_EQ(encodeBlockProgress({back[i]}), encodeBlockProgress({tiles[i]}));
  }
  EXPECT_FALSE(back[0].blocks[3].active[1]);
  EXPECT_EQ(back[0].blocks[3].counted[1], 5u);
  EXPECT_FLOAT_EQ(back[0].blocks[3].latest[1], 3e-4f);
}

TEST(BlockProgressCodec, AFileFromBeforeTargetErrorJobsCountsEveryPass) {
  const std::vector<TileProgress> back = decodeBlockProgress({3, 3, 2, 2}, {}, kGrid, 9, false);
  for (const TileProgress& t : back)
    for (const BlockProgress& b : t.blocks) {
      EXPECT_TRUE(b.active[0] && b.active[1]);
      EXPECT_EQ(b.counted[0], t.rendered);
    }
}

TEST(BlockProgressCodec, RefusesProgressThatDoesNotHoldTogether) {
  const std::vector<TileProgress> tiles = someProgress();
  const std::vector<uint32_t> rendered = renderedOf(tiles), words = encodeBlockProgress(tiles);
  auto refused = [&](std::vector<uint32_t> r, std::vector<uint32_t> w, size_t passes, bool adaptive) {
    EXPECT_THROW(decodeBlockProgress(r, w, kGrid, passes, adaptive), std::runtime_error);
  };
  refused({7, 7, 7}, words, 9, true);                                 // a tile short
  refused(rendered, {words.begin(), words.end() - 1}, 9, true);       // a word short
  std::vector<uint32_t> longer = words;
  longer.push_back(0);
  refused(rendered, longer, 9, true);                                 // a word over
  refused(rendered, words, 6, true);                                  // more passes than the schedule
  refused(rendered, words, 9, false);                                 // a stopped half in a fixed-spp job
  std::vector<uint32_t> bad = words;
  bad[2] = 4;                                                         // active bits beyond the two halves
  refused(rendered, bad, 9, true);
  bad = words;
  bad[0] = 8;                                                         // a half counting more than was rendered
  refused(rendered, bad, 9, true);
  bad = words;
  bad[0] = 6;                                                         // an active half missing a pass
  refused(rendered, bad, 9, true);
}

TEST(BlockProgressCodec, PassEndsReadBackAsTheSchedule) {
  for (const PassGrowth growth : {PassGrowth::Doubling, PassGrowth::Fine}) {
    const std::vector<SampleRange> passes = passSchedule(1000, growth);
    std::vector<uint32_t> ends;
    for (const SampleRange& p : passes) ends.push_back(p.end);
    const std::vector<SampleRange> back = passesFromEnds(ends, 1000);
    ASSERT_EQ(back.size(), passes.size());
    for (size_t i = 0; i < passes.size(); ++i) {
      EXPECT_EQ(back[i].begin, passes[i].begin);
      EXPECT_EQ(back[i].end, passes[i].end);
    }
  }
  auto refused = [](std::vector<uint32_t> ends, uint32_t spp) {
    EXPECT_THROW(passesFromEnds(ends, spp), std::runtime_error);
  };
  refused({}, 4);
  refused({1, 2, 4}, 8);                         // not ending at spp
  refused({1, 1, 2}, 2);                         // not increasing
  refused({1, 2, 5, 8}, 8);                      // 3 samples: not a power of two
  refused({1, 2, 3, 7, 8}, 8);                   // 4 samples from 3: not aligned to their size
  refused(std::vector<uint32_t>(65, 1), 1);      // more passes than any schedule has
}

}  // namespace
}  // namespace tessera
