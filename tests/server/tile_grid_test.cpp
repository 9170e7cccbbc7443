// TileGrid computes what tileGrid() lists: the same rectangles in the same
// order, so that a job's tasks (and its image's bits) do not change.
#include "jobs/tile_grid.h"

#include <gtest/gtest.h>

namespace tessera {
namespace {

TEST(TileGrid, MatchesTheListedTiles) {
  for (int w : {1, 7, 32, 33, 100})
    for (int h : {1, 8, 31, 64})
      for (int size : {1, 8, 32}) {
        const std::vector<TileRect> listed = tileGrid(w, h, size);
        const TileGrid grid(w, h, size);
        ASSERT_EQ(grid.count(), listed.size()) << w << "x" << h << " / " << size;
        for (uint32_t i = 0; i < listed.size(); ++i) {
          const TileRect r = grid.rect(i);
          EXPECT_EQ(r.x0, listed[i].x0);
          EXPECT_EQ(r.y0, listed[i].y0);
          EXPECT_EQ(r.x1, listed[i].x1);
          EXPECT_EQ(r.y1, listed[i].y1);
        }
      }
}

TEST(TileGrid, ALargeGridHoldsNothingPerTile) {
  const TileGrid grid(8192, 8192, 8);
  EXPECT_EQ(grid.count(), 1024u * 1024u);
  EXPECT_LE(sizeof(grid), 16u);
  const TileRect last = grid.rect(uint32_t(grid.count() - 1));
  EXPECT_EQ(last.x1, 8192);
  EXPECT_EQ(last.y1, 8192);
}

}  // namespace
}  // namespace tessera
