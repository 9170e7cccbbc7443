// The benchmark's ray recording (render/ray_recording.h): while a
// ScopedRayRecording lives, the thread's Scene::intersect/occluded calls are
// kept, exactly the rays the render counts, in the order traced, up to the
// limit; outside the scope, and on other threads, nothing is kept.
#include <gtest/gtest.h>

#include <thread>

#include "render/ray_recording.h"
#include "render/render.h"
#include "render/sampler.h"

#include "lit_room.h"

namespace tessera {
namespace {

TEST(RayRecording, KeepsExactlyTheRaysTheRenderTraces) {
  const auto scene = litRoom();
  RenderSettings s;
  s.width = s.height = 8;
  const Camera cam = cameraFor(*scene, s);
  const TileRect tile{0, 0, 8, 8};
  RayRecording rec;  // no limit
  TileResult r;
  {
    const ScopedRayRecording scope(rec);
    r = renderTile(*scene, cam, s, tile, SampleRange{0, 4});
  }
  EXPECT_GT(r.counters.rays.occluded, 0u);
  EXPECT_EQ(rec.intersect.size(), r.counters.rays.intersect);
  EXPECT_EQ(rec.occluded.size(), r.counters.rays.occluded);
  // The first ray is pixel (0, 0)'s first camera ray, jitter included.
  const PixelSampler pixel(s.sampler, s.seed, 0);
  Sampler sampler(pixel, 0);
  const vec2 jitter = sampler.get2D();
  const Ray first = cam.generateRay(jitter.x, jitter.y, 8, 8);
  EXPECT_EQ(rec.intersect[0].origin, first.origin);
  EXPECT_EQ(rec.intersect[0].direction, first.direction);

  // Out of scope: nothing more is kept.
  renderTile(*scene, cam, s, tile, SampleRange{0, 4});
  EXPECT_EQ(rec.intersect.size(), r.counters.rays.intersect);

  // The limit caps each kind.
  RayRecording capped;
  capped.limit = 10;
  {
    const ScopedRayRecording scope(capped);
    renderTile(*scene, cam, s, tile, SampleRange{0, 4});
  }
  EXPECT_EQ(capped.intersect.size(), 10u);
  EXPECT_EQ(capped.occluded.size(), 10u);

  // Another thread's rays are not this thread's recording.
  RayRecording mine;
  {
    const ScopedRayRecording scope(mine);
    std::thread other([&] { renderTile(*scene, cam, s, tile, SampleRange{0, 4}); });
    other.join();
  }
  EXPECT_TRUE(mine.intersect.empty());
  EXPECT_TRUE(mine.occluded.empty());
}

}  // namespace
}  // namespace tessera
