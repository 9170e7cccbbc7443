// The scheduler's rules, against a FakeWorkQueue that plays the workers: the
// order tasks go out in, how results are stitched, and what lost, failed,
// duplicate and late tasks do to a job.
#include "jobs/scheduler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <ostream>
#include <random>
#include <set>
#include <string>

#include "fake_work_queue.h"
#include "service_data.h"

namespace tessera {

// Failures name the state, not its bytes.
void PrintTo(JobState s, std::ostream* os) { *os << jobStateName(s); }

namespace {

using json = nlohmann::json;

// 16x16 in 8x8 tiles: 4 tiles; spp 4: passes of 1, 1 and 2 samples.
constexpr size_t kTiles = 4, kPasses = 3;

class SchedulerTest : public testing::Test {
 protected:
  explicit SchedulerTest(size_t capacity = 0) : queue(capacity), scheduler(queue, *data.store, *data.assets) {
    queue.start(&scheduler);
  }

  std::string submit(json fields = json::object()) {
    json body = {{"scene", data.scene}, {"width", 16}, {"height", 16}, {"spp", 4}, {"tile", 8}};
    body.update(fields);
    return scheduler.submit(JobSpec::parse(body, JobLimits{}, *data.assets));
  }
  JobStatus status(const std::string& id) { return *scheduler.status(id); }
  std::vector<proto::RenderTask> tasksOf(const std::string& job) const {
    std::vector<proto::RenderTask> out;
    for (const auto& t : queue.dispatched)
      if (t.job_id() == job) out.push_back(t);
    return out;
  }
  std::vector<std::string> eventTypes(const std::string& id) {
    std::vector<JobEvent> events;
    bool terminal = false;
    scheduler.events(id, 0, events, terminal, std::chrono::milliseconds(0));
    std::vector<std::string> types;
    for (const JobEvent& e : events) types.push_back(e.type);
    return types;
  }

  std::string lastEvent(const std::string& id) {
    const auto types = eventTypes(id);
    return types.empty() ? "" : types.back();
  }

  ServiceData data;
  FakeWorkQueue queue;
  Scheduler scheduler;
};

// Room for every task of a job at once.
class SchedulerWithRoomTest : public SchedulerTest {
 protected:
  SchedulerWithRoomTest() : SchedulerTest(100) {}
};

TEST_F(SchedulerTest, AHigherPriorityJobIsDispatchedFirst) {
  const std::string low = submit({{"priority", 1}});
  const std::string high = submit({{"priority", 5}});
  ASSERT_TRUE(queue.dispatched.empty());  // no room yet: both wait
  queue.setCapacity(1);
  ASSERT_EQ(queue.dispatched.size(), 1u);
  EXPECT_EQ(queue.dispatched[0].job_id(), high);
  EXPECT_EQ(status(low).state, JobState::Queued);
  EXPECT_EQ(status(high).state, JobState::Running);
}

TEST_F(SchedulerTest, JobsOfOnePriorityGoInSubmissionOrder) {
  const std::string first = submit();
  const std::string second = submit();
  queue.setCapacity(kTiles * kPasses + 1);
  ASSERT_EQ(queue.dispatched.size(), kTiles * kPasses + 1);
  for (size_t i = 0; i < kTiles * kPasses; ++i) EXPECT_EQ(queue.dispatched[i].job_id(), first) << "task " << i;
  EXPECT_EQ(queue.dispatched.back().job_id(), second);
}

TEST_F(SchedulerWithRoomTest, EarlierPassesGoFirstWithinAJob) {
  const std::string id = submit();
  const auto tasks = tasksOf(id);
  ASSERT_EQ(tasks.size(), kTiles * kPasses);
  for (size_t i = 0; i < tasks.size(); ++i) {
    EXPECT_EQ(tasks[i].pass_index(), i / kTiles) << "task " << i;
    EXPECT_EQ(tasks[i].tile_index(), i % kTiles) << "task " << i;
  }
  EXPECT_EQ(tasks[0].sample_begin(), 0u);
  EXPECT_EQ(tasks[kTiles].sample_begin(), 1u);
  EXPECT_EQ(tasks[2 * kTiles].sample_end(), 4u);
}

TEST_F(SchedulerWithRoomTest, TheTilesCoverTheImageRowByRow) {
  const std::string id = submit({{"width", 20}, {"height", 12}});  // 3x2 tiles, the last column and row cut
  const auto tasks = tasksOf(id);
  ASSERT_EQ(tasks.size(), 6u * kPasses);
  EXPECT_EQ(status(id).tilesTotal, 6u * kPasses);
  const auto& last = tasks[5];
  EXPECT_EQ(last.x0(), 16u);
  EXPECT_EQ(last.x1(), 20u);
  EXPECT_EQ(last.y0(), 8u);
  EXPECT_EQ(last.y1(), 12u);
  EXPECT_EQ(tasks[1].x0(), 8u);
  EXPECT_EQ(tasks[1].y0(), 0u);
}

TEST_F(SchedulerWithRoomTest, AResultOfALaterPassWaitsForTheEarlierOne) {
  const std::string id = submit();
  const auto tasks = tasksOf(id);
  queue.deliver(tasks[kTiles]);  // pass 1 of tile 0, before its pass 0
  EXPECT_EQ(status(id).tilesDone, 0u) << "pass 1 was added before pass 0";
  queue.deliver(tasks[0]);
  EXPECT_EQ(status(id).tilesDone, 2u) << "the waiting pass 1 was not added after pass 0";
}

// Added in pass order, a tile's sums are the same bits whatever order its
// results came in: (a + b) + c is not a + (b + c) in floating point.
TEST_F(SchedulerWithRoomTest, TheImageIsTheSameBitsWhateverOrderResultsArrive) {
  const double values[kPasses] = {0.1, 1e16, 0.3};
  auto render = [&](std::vector<size_t> order) {
    const std::string id = submit();
    const auto tasks = tasksOf(id);
    for (size_t pass : order)
      for (size_t tile = 0; tile < kTiles; ++tile) queue.deliver(tasks[pass * kTiles + tile], values[pass]);
    EXPECT_EQ(status(id).state, JobState::Done);
    return *scheduler.imageExr(id);
  };
  const std::string inOrder = render({0, 1, 2});
  EXPECT_EQ(render({2, 1, 0}), inOrder);
  EXPECT_EQ(render({1, 2, 0}), inOrder);
}

TEST_F(SchedulerWithRoomTest, EveryPassDoneMakesTheJobDone) {
  const std::string id = submit();
  for (const auto& t : tasksOf(id)) queue.deliver(t);
  const JobStatus s = status(id);
  EXPECT_EQ(s.state, JobState::Done);
  EXPECT_EQ(s.samplesDone, 4u);
  EXPECT_EQ(s.passesDone, kPasses);
  EXPECT_EQ(s.tilesDone, kTiles * kPasses);
  const std::vector<std::string> expected = {"progress", "preview", "progress", "preview", "progress", "preview", "done"};
  EXPECT_EQ(eventTypes(id), expected);
}

TEST_F(SchedulerTest, ALostTaskIsDispatchedAgainBeforeNewOnes) {
  const std::string id = submit();
  queue.setCapacity(1);
  ASSERT_EQ(queue.dispatched.size(), 1u);
  queue.lose(queue.dispatched[0], /*wasRunning=*/true);
  ASSERT_EQ(queue.dispatched.size(), 2u);
  EXPECT_EQ(queue.dispatched[1].task_id(), queue.dispatched[0].task_id());
  EXPECT_EQ(queue.dispatched[1].attempt(), 1u);  // the worker sees a task that killed one before it
  queue.deliver(queue.dispatched[1]);
  ASSERT_EQ(queue.dispatched.size(), 3u);
  EXPECT_EQ(queue.dispatched[2].tile_index(), 1u);
  EXPECT_EQ(status(id).tilesDone, 1u);
  EXPECT_EQ(scheduler.metrics().tasksLost, 1u);
}

TEST_F(SchedulerWithRoomTest, ADuplicateResultIsDroppedAndCounted) {
  const std::string id = submit();
  const auto tasks = tasksOf(id);
  const proto::TaskResult result = FakeWorkQueue::resultFor(tasks[0], 0.5);
  queue.deliver(result);
  queue.deliver(result);  // a lease ran out, and both workers answered
  EXPECT_EQ(status(id).tilesDone, 1u);
  EXPECT_EQ(status(id).duplicatesDropped, 1u);
  EXPECT_EQ(scheduler.metrics().duplicatesDropped, 1u);
}

TEST_F(SchedulerWithRoomTest, AResultOfADoneJobIsCountedAsADuplicate) {
  const std::string id = submit();
  const auto tasks = tasksOf(id);
  for (const auto& t : tasks) queue.deliver(t);
  queue.deliver(tasks[3]);
  EXPECT_EQ(status(id).state, JobState::Done);
  EXPECT_EQ(status(id).duplicatesDropped, 1u);
  EXPECT_EQ(status(id).tilesDone, kTiles * kPasses);
}

TEST_F(SchedulerWithRoomTest, CancelStopsDispatchAndMarksTheJobCanceled) {
  const std::string id = submit();
  const size_t handedOut = queue.dispatched.size();
  ASSERT_TRUE(scheduler.cancel(id));
  EXPECT_EQ(status(id).state, JobState::Canceled);
  EXPECT_EQ(queue.canceledJobs, std::vector<std::string>{id});  // the workers drop its tasks
  queue.setCapacity(200);
  EXPECT_EQ(queue.dispatched.size(), handedOut);
  EXPECT_EQ(lastEvent(id), "canceled");
  EXPECT_TRUE(scheduler.cancel(id));  // again: changes nothing
  EXPECT_EQ(eventTypes(id).size(), 1u);
  EXPECT_FALSE(scheduler.cancel("jnosuchjob"));
}

TEST_F(SchedulerWithRoomTest, CancelingGivesTheSlotsToTheNextJob) {
  const std::string first = submit({{"width", 64}, {"height", 64}, {"spp", 64}});  // 448 tasks
  const std::string second = submit();
  ASSERT_TRUE(tasksOf(second).empty());  // the first job's tasks fill the window
  scheduler.cancel(first);
  EXPECT_EQ(tasksOf(second).size(), kTiles * kPasses);
}

TEST_F(SchedulerWithRoomTest, AResultAfterCancelIsIgnored) {
  const std::string id = submit();
  const auto tasks = tasksOf(id);
  queue.deliver(tasks[0]);
  scheduler.cancel(id);
  queue.deliver(tasks[1]);
  const JobStatus s = status(id);
  EXPECT_EQ(s.state, JobState::Canceled);
  EXPECT_EQ(s.tilesDone, 1u);
  EXPECT_EQ(s.duplicatesDropped, 0u);
  EXPECT_EQ(lastEvent(id), "canceled");
}

TEST_F(SchedulerTest, ATaskThatKilledThreeWorkersFailsTheJob) {
  const std::string id = submit();
  queue.setCapacity(1);
  for (int death = 1; death < Scheduler::kMaxWorkerDeathsPerTask; ++death) {
    queue.lose(queue.dispatched.back(), /*wasRunning=*/true);
    EXPECT_EQ(status(id).state, JobState::Running) << "after " << death << " deaths";
  }
  ASSERT_EQ(queue.dispatched.size(), size_t(Scheduler::kMaxWorkerDeathsPerTask));
  queue.lose(queue.dispatched.back(), /*wasRunning=*/true);
  const JobStatus s = status(id);
  EXPECT_EQ(s.state, JobState::Failed);
  EXPECT_NE(s.error.find("killed its worker 3 times"), std::string::npos) << s.error;
  EXPECT_EQ(queue.canceledJobs, std::vector<std::string>{id});
  EXPECT_EQ(lastEvent(id), "failed");
}

TEST_F(SchedulerTest, ATaskLostWhileWaitingInAWorkersQueueIsNoDeath) {
  const std::string id = submit();
  queue.setCapacity(1);
  for (int i = 0; i < 5; ++i) queue.lose(queue.dispatched.back(), /*wasRunning=*/false);
  EXPECT_EQ(status(id).state, JobState::Running);
  EXPECT_EQ(queue.dispatched.back().attempt(), 0u);
}

TEST_F(SchedulerWithRoomTest, AWorkersRefusalFailsTheJobWithItsMessage) {
  const std::string id = submit();
  queue.fail(tasksOf(id)[0], "the scene has no camera");
  const JobStatus s = status(id);
  EXPECT_EQ(s.state, JobState::Failed);
  EXPECT_NE(s.error.find("the scene has no camera"), std::string::npos) << s.error;
}

TEST_F(SchedulerWithRoomTest, AMalformedResultIsDispatchedAgain) {
  const std::string id = submit();
  const auto tasks = tasksOf(id);
  proto::TaskResult result = FakeWorkQueue::resultFor(tasks[0], 0.5);
  result.mutable_sum()->RemoveLast();
  const size_t before = queue.dispatched.size();
  queue.deliver(result);
  EXPECT_EQ(status(id).tilesDone, 0u);
  ASSERT_EQ(queue.dispatched.size(), before + 1);
  EXPECT_EQ(queue.dispatched.back().task_id(), tasks[0].task_id());
}

TEST_F(SchedulerTest, AQueuedJobHoldsNoPerTileState) {
  JobLimits limits;
  const json body = {{"scene", data.scene}, {"width", 8192}, {"height", 8192}, {"spp", 1024}, {"tile", 32}};
  const std::string id = scheduler.submit(JobSpec::parse(body, limits, *data.assets));
  EXPECT_EQ(status(id).tilesTotal, 65536u * 11);  // 256x256 tiles, 11 passes
  // Before, its tile rectangles and pass counts alone were 1.3 MB.
  EXPECT_LT(*scheduler.bytesHeld(id), 4096u) << "a queued job holds per-tile state";
  queue.setCapacity(1);
  EXPECT_GE(*scheduler.bytesHeld(id), 65536u * sizeof(uint32_t)) << "dispatched without its per-tile pass counts";
  scheduler.cancel(id);
  EXPECT_LT(*scheduler.bytesHeld(id), 4096u) << "an ended job keeps its per-tile state";
}

TEST_F(SchedulerWithRoomTest, ARestartResumesAfterTheLastCheckpointedPass) {
  const std::string id = submit();
  const auto tasks = tasksOf(id);
  for (size_t tile = 0; tile < kTiles; ++tile) queue.deliver(tasks[tile]);  // pass 0 of every tile
  queue.deliver(tasks[kTiles]);  // pass 1 of tile 0: not in the checkpoint's pass, rendered again
  data.store->flush();

  JobStore store(data.dir);
  FakeWorkQueue workers(100);
  Scheduler restarted(workers, store, *data.assets);
  restarted.restore();
  workers.start(&restarted);
  const JobStatus s = *restarted.status(id);
  EXPECT_EQ(s.state, JobState::Queued);
  EXPECT_EQ(s.samplesDone, 1u);
  workers.setCapacity(100);
  ASSERT_EQ(workers.dispatched.size(), kTiles * (kPasses - 1));
  EXPECT_EQ(workers.dispatched[0].pass_index(), 1u);
  for (const auto& t : workers.dispatched) workers.deliver(t);
  EXPECT_EQ(restarted.status(id)->state, JobState::Done);
}

// Target-error jobs (render/adaptive_sampling.h). A worker's answer here is
// a value per (tile, pass): tile 0 the same every pass (its error is 0 at
// once), the others alternating around 1 by amounts that fall at different
// rates, so that their tiles stop at different passes.
// The server started again on the same data folder, with workers that have
// room for every task.
struct Restarted {
  explicit Restarted(ServiceData& data) : store(data.dir), scheduler(workers, store, *data.assets) {
    scheduler.restore();
    workers.start(&scheduler);
    workers.setCapacity(100);
  }
  JobStore store;
  FakeWorkQueue workers{100};
  Scheduler scheduler;
};

class TargetErrorTest : public SchedulerWithRoomTest {
 protected:
  static constexpr uint32_t kCap = 256;
  std::string submitTarget(json fields = json::object()) {
    // (TargetErrorTest's falls, below, and SplitHalvesTest's halves assume 2e-3.)
    json body = {{"spp", kCap}, {"target_error", 2e-3}};
    body.update(fields);
    return submit(body);
  }
  // A result whose every pixel's samples are value(x, y) (the fake queue's has one value for all).
  static proto::TaskResult resultOfPixels(const proto::RenderTask& t, const std::function<double(uint32_t, uint32_t)>& value) {
    proto::TaskResult r = FakeWorkQueue::resultFor(t, 0.0);
    r.clear_sum();
    r.clear_sum_squares();
    const double samples = t.sample_end() - t.sample_begin();
    for (uint32_t y = t.y0(); y < t.y1(); ++y)
      for (uint32_t x = t.x0(); x < t.x1(); ++x) {
        const double v = value(x, y);
        for (int c = 0; c < 3; ++c) {
          r.add_sum(v * samples);
          r.add_sum_squares(v * v * samples);
        }
      }
    return r;
  }
  static double valueOf(const proto::RenderTask& t) {
    // Under the allowance chosen at 16 samples the tiles stop after passes 4, 5, 6 and 6.
    const double falls[kTiles] = {0.0, 0.3, 0.6, 0.7};
    const double amplitude = t.tile_index() == 0 ? 0.0 : std::pow(falls[t.tile_index()], double(t.pass_index()));
    return 1.0 + ((t.pass_index() & 1) ? amplitude : -amplitude);
  }
  // Delivers the job's outstanding tasks, picked by `pick` among those
  // dispatched and not yet answered, until none is left.
  void run(const std::string& id, const std::function<size_t(size_t)>& pick) {
    std::set<std::string> answered;
    for (;;) {
      std::vector<proto::RenderTask> open;
      for (const auto& t : tasksOf(id))
        if (!answered.count(t.task_id())) open.push_back(t);
      if (open.empty()) return;
      const proto::RenderTask task = open[pick(open.size())];
      answered.insert(task.task_id());
      queue.deliver(task, valueOf(task));
    }
  }
};

// Tiles whose two checkerboard halves differ: half 0's pixels vary as tile
// 1's above, half 1's as tile 3's, so half 1 (deciding on half 0) stops at
// 24 samples and half 0 at 64, and the tile renders half 1 uncounted from
// 24 on (the rendered sums apart from the image's).
class SplitHalvesTest : public TargetErrorTest {
 protected:
  static proto::TaskResult resultOf(const proto::RenderTask& t) {
    return resultOfPixels(t, [&](uint32_t x, uint32_t y) {
      const double fall = pixelHalf(int(x), int(y)) == 0 ? 0.3 : 0.7;
      const double amplitude = std::pow(fall, double(t.pass_index()));
      return 1.0 + ((t.pass_index() & 1) ? amplitude : -amplitude);
    });
  }
  static void deliverAll(FakeWorkQueue& q, const std::string& id, size_t limit = SIZE_MAX) {
    std::set<std::string> answered;
    for (size_t i = 0; i < q.dispatched.size() && answered.size() < limit; ++i) {
      const proto::RenderTask t = q.dispatched[i];
      if (t.job_id() != id || !answered.insert(t.task_id()).second) continue;
      q.deliver(resultOf(t));
    }
  }
};

TEST_F(SplitHalvesTest, AStoppedHalfIsRenderedButNotCountedAndSurvivesARestart) {
  const std::string uninterrupted = submitTarget();
  deliverAll(queue, uninterrupted);
  ASSERT_EQ(status(uninterrupted).state, JobState::Done);
  const std::string expected = *scheduler.imageExr(uninterrupted);
  const JobStatus done = status(uninterrupted);
  // Half 0 pixels hold 64 samples, half 1's 24: the mean of the two.
  EXPECT_DOUBLE_EQ(done.samplesMean, (64.0 + 24.0) / 2.0);
  EXPECT_EQ(done.stopReason, "target_error");

  // The same job, stopped after its half 1 stopped (at 24 samples, the 6th
  // pass of each tile) and restarted after the 7th (32 samples).
  const std::string id = submitTarget();
  deliverAll(queue, id, kTiles * 7);
  ASSERT_EQ(status(id).state, JobState::Running);
  EXPECT_DOUBLE_EQ(status(id).samplesMean, (32.0 + 24.0) / 2.0) << "half 1 no longer counts";
  data.store->flush();
  Restarted again(data);
  FakeWorkQueue& workers = again.workers;
  Scheduler& restarted = again.scheduler;
  deliverAll(workers, id);
  ASSERT_EQ(restarted.status(id)->state, JobState::Done);
  EXPECT_EQ(*restarted.imageExr(id), expected) << "the same bits as the job that was not interrupted";
}

// The same image as one 16x16 tile: its four 8x8 blocks vary as the four
// 8x8 tiles above do, and a block not live in the task comes back as zeros,
// as a worker renders it.
class BlocksTest : public TargetErrorTest {
 protected:
  static proto::TaskResult resultOf(const proto::RenderTask& t) {
    return resultOfPixels(t, [&](uint32_t x, uint32_t y) {
      const uint32_t block = x / 8 + 2 * (y / 8);  // the one tile is the image
      proto::RenderTask asTile = t;
      asTile.set_tile_index(block);
      return blockIsLive(t.live_blocks(), block) ? valueOf(asTile) : 0.0;
    });
  }
  // Answers every task once (`tamper` may change a result first), until none is left.
  void answerAll(const std::string& id, const std::function<void(proto::TaskResult&)>& tamper = {}) {
    for (size_t i = 0; i < queue.dispatched.size(); ++i) {
      const proto::RenderTask t = queue.dispatched[i];
      if (t.job_id() != id) continue;
      proto::TaskResult r = resultOf(t);
      if (tamper) tamper(r);
      queue.deliver(r);
    }
  }
  std::string eightPixelTiles() {
    const std::string id = submitTarget();
    run(id, [](size_t) { return 0; });
    EXPECT_EQ(status(id).state, JobState::Done);
    return *scheduler.imageExr(id);
  }
};

TEST_F(BlocksTest, ATilesBlocksStopApartAndTheImageIsThatOfEightPixelTiles) {
  const std::string expected = eightPixelTiles();
  const std::string id = submitTarget({{"tile", 16}});
  answerAll(id);
  ASSERT_EQ(status(id).state, JobState::Done);
  EXPECT_EQ(status(id).stopReason, "target_error");
  std::set<std::string> masks;
  for (const auto& t : tasksOf(id)) masks.insert(t.live_blocks());
  // All four, then without block 0 (stopped at 16 samples), then only blocks 2 and 3.
  EXPECT_EQ(masks, (std::set<std::string>{"", "\x0e", "\x0c"}));
  EXPECT_EQ(*scheduler.imageExr(id), expected) << "the same bits as in 8x8 tiles";
}

TEST_F(BlocksTest, AResultRenderedForOtherBlocksIsDroppedAndRenderedAgain) {
  const std::string expected = eightPixelTiles();
  const std::string id = submitTarget({{"tile", 16}});
  size_t tampered = 0;
  // A worker that skipped block 1 of a pass that renders all four (its
  // zeros would count as samples of a block still rendering).
  answerAll(id, [&](proto::TaskResult& r) {
    if (!r.live_blocks().empty() || r.pass_index() < 2 || tampered++ > 0) return;
    r.set_live_blocks("\x0d");
    for (int y = 0; y < 8; ++y)
      for (int x = 8; x < 16; ++x)
        for (int c = 0; c < 3; ++c) {
          r.set_sum((y * 16 + x) * 3 + c, 0.0);
          r.set_sum_squares((y * 16 + x) * 3 + c, 0.0);
        }
  });
  ASSERT_EQ(tampered > 0, true);
  ASSERT_EQ(status(id).state, JobState::Done);
  EXPECT_EQ(*scheduler.imageExr(id), expected);
  std::map<std::string, int> sent;
  for (const auto& t : tasksOf(id)) ++sent[t.task_id()];
  EXPECT_EQ(std::count_if(sent.begin(), sent.end(), [](const auto& kv) { return kv.second == 2; }), 1)
      << "the task of the dropped result went out again";
}

TEST_F(BlocksTest, AResultForEveryBlockIsTakenForTheLiveOnes) {
  const std::string expected = eightPixelTiles();
  const std::string id = submitTarget({{"tile", 16}});
  // A worker that renders whole tiles (one from before live_blocks, which
  // echoes nothing): the blocks that stopped are left out when it is added.
  for (size_t i = 0; i < queue.dispatched.size(); ++i) {
    proto::RenderTask t = queue.dispatched[i];
    if (t.job_id() != id) continue;
    t.clear_live_blocks();
    proto::TaskResult r = resultOf(t);
    r.clear_live_blocks();
    r.clear_sample_begin();
    r.clear_sample_end();
    queue.deliver(r);
  }
  ASSERT_EQ(status(id).state, JobState::Done);
  EXPECT_EQ(*scheduler.imageExr(id), expected);
  std::set<std::string> sent;
  for (const auto& t : tasksOf(id)) EXPECT_TRUE(sent.insert(t.task_id()).second) << "nothing sent twice";
}

TEST_F(BlocksTest, AWorkerThatKeepsRenderingOtherSamplesFailsTheJob) {
  const std::string id = submitTarget({{"tile", 16}});
  answerAll(id, [](proto::TaskResult& r) { r.set_sample_end(r.sample_end() + 1); });
  const JobStatus s = status(id);
  EXPECT_EQ(s.state, JobState::Failed);
  EXPECT_NE(s.error.find("other blocks or samples"), std::string::npos) << s.error;
  EXPECT_EQ(tasksOf(id).size(), size_t(Scheduler::kMaxWrongResultsPerTask)) << "sent again until the limit";
}

TEST_F(TargetErrorTest, ATilesNextPassIsDispatchedOnlyOnceItsLastIsAdded) {
  const std::string id = submitTarget();
  auto tasks = tasksOf(id);
  ASSERT_EQ(tasks.size(), kTiles) << "only the first pass is known to be wanted";
  for (const auto& t : tasks) EXPECT_EQ(t.pass_index(), 0u);
  queue.deliver(tasks[2], valueOf(tasks[2]));
  tasks = tasksOf(id);
  ASSERT_EQ(tasks.size(), kTiles + 1);
  EXPECT_EQ(tasks.back().tile_index(), 2u);
  EXPECT_EQ(tasks.back().pass_index(), 1u);
}

TEST_F(TargetErrorTest, TilesStopApartAndTheJobEndsDoneAtTheTarget) {
  const std::string id = submitTarget();
  run(id, [](size_t) { return 0; });
  const JobStatus s = status(id);
  ASSERT_EQ(s.state, JobState::Done);
  EXPECT_EQ(s.stopReason, "target_error");
  std::map<uint32_t, uint32_t> lastPass;  // tile -> its last pass
  for (const auto& t : tasksOf(id)) lastPass[t.tile_index()] = std::max(lastPass[t.tile_index()], t.pass_index());
  // Tile 0 never varies: it stops at the rule's 16 samples (pass 4: 1,1,2,4,8).
  EXPECT_EQ(lastPass[0], 4u);
  EXPECT_EQ(lastPass[1], 5u);
  EXPECT_EQ(lastPass[2], 6u);
  EXPECT_EQ(lastPass[3], 6u);
  EXPECT_GT(s.errorEstimate, 0.0);
  EXPECT_LE(s.errorEstimate, 2e-3);
  EXPECT_GT(s.samplesMean, 16.0);
  EXPECT_LT(s.samplesMean, double(kCap));
}

TEST_F(TargetErrorTest, TheImageIsTheSameBitsWhateverOrderResultsArrive) {
  auto image = [&](const std::function<size_t(size_t)>& pick) {
    const std::string id = submitTarget();
    run(id, pick);
    EXPECT_EQ(status(id).state, JobState::Done);
    return *scheduler.imageExr(id);
  };
  const std::string first = image([](size_t) { return 0; });
  EXPECT_EQ(image([](size_t n) { return n - 1; }), first) << "newest first";
  std::mt19937 rng(7);
  EXPECT_EQ(image([&](size_t n) { return size_t(rng() % n); }), first) << "random order";
}

TEST_F(TargetErrorTest, TheSppCapEndsATileThatNeverMeetsTheTarget) {
  const std::string id = submitTarget({{"spp", 32}, {"target_error", 1e-9}});
  run(id, [](size_t) { return 0; });
  const JobStatus s = status(id);
  ASSERT_EQ(s.state, JobState::Done);
  EXPECT_EQ(s.stopReason, "spp");
  // Tile 0 stops at 16 samples (5 passes); the others run all 7 passes of 32
  // (a target-error job's schedule: 1, 2, 4, 8, 16, 24, 32).
  EXPECT_EQ(tasksOf(id).size(), 5 + (kTiles - 1) * passSchedule(32, PassGrowth::Fine).size());
}

TEST_F(TargetErrorTest, ARestartResumesToTheSameBits) {
  const std::string uninterrupted = submitTarget();
  run(uninterrupted, [](size_t) { return 0; });
  const std::string expected = *scheduler.imageExr(uninterrupted);

  const std::string id = submitTarget();
  // Tiles 0 and 1 stop (after 5 and 6 passes), the others go on; then the server stops.
  for (int step = 0; step < 22; ++step) {
    const auto tasks = tasksOf(id);
    queue.deliver(tasks[size_t(step)], valueOf(tasks[size_t(step)]));
  }
  EXPECT_EQ(status(id).state, JobState::Running);
  EXPECT_EQ(status(id).tilesActive, 2u);
  data.store->flush();

  Restarted again(data);
  FakeWorkQueue& workers = again.workers;
  Scheduler& restarted = again.scheduler;
  std::set<std::string> answered;
  for (size_t i = 0; i < workers.dispatched.size(); ++i) {
    const proto::RenderTask t = workers.dispatched[i];
    if (t.job_id() != id || !answered.insert(t.task_id()).second) continue;
    workers.deliver(t, valueOf(t));
  }
  ASSERT_EQ(restarted.status(id)->state, JobState::Done);
  EXPECT_EQ(restarted.status(id)->stopReason, "target_error");
  EXPECT_EQ(*restarted.imageExr(id), expected) << "the same bits as the job that was not interrupted";
}

// A checkpoint as the version before per-block decisions wrote it: the
// progress eight words a tile (its passes first), no pass ends. Made from
// one of today's of a job whose tiles are one block each.
std::string checkpointBeforeBlocks(const std::string& bytes) {
  size_t at = 8;
  auto section = [&](size_t element) {
    uint64_t n;
    std::memcpy(&n, bytes.data() + at, 8);
    const std::string s = bytes.substr(at, 8 + size_t(n) * element);
    at += s.size();
    return s;
  };
  auto raw = [&] {
    const std::string s = bytes.substr(at, 8);
    at += 8;
    return s;
  };
  std::string out = bytes.substr(0, 8);
  out += section(8);  // sums
  out += section(8);  // squares
  out += section(4);  // counts
  const std::string rendered = section(4);
  out += rendered;
  out += raw();  // non-finite count
  const std::string blocks = section(4);
  std::vector<uint32_t> words;
  const size_t tiles = (rendered.size() - 8) / 4;
  for (size_t t = 0; t < tiles; ++t) {
    uint32_t w;
    std::memcpy(&w, rendered.data() + 8 + t * 4, 4);
    words.push_back(w);
    for (size_t k = 0; k < 7; ++k) {
      std::memcpy(&w, blocks.data() + 8 + (t * 7 + k) * 4, 4);
      words.push_back(w);
    }
  }
  const uint64_t n = words.size();
  out.append(reinterpret_cast<const char*>(&n), 8);
  out.append(reinterpret_cast<const char*>(words.data()), words.size() * 4);
  out += section(8);  // rendered sums
  out += raw();       // samples accepted
  out += section(8);  // allowance; and no pass ends
  EXPECT_EQ(section(4).size(), 8 + 4 * passSchedule(256, PassGrowth::Fine).size()) << "today's ends the file";
  EXPECT_EQ(at, bytes.size());
  return out;
}

TEST_F(TargetErrorTest, ACheckpointFromBeforePerBlockDecisionsGoesOnWithItsDoublingPasses) {
  const std::string id = submitTarget();
  // The first 16 samples of every tile (passes 0-4: the same in both schedules), then the server stops.
  std::set<std::string> answered;
  for (size_t i = 0; i < queue.dispatched.size(); ++i) {
    const proto::RenderTask t = queue.dispatched[i];
    if (t.job_id() != id || t.pass_index() > 4 || !answered.insert(t.task_id()).second) continue;
    queue.deliver(t, valueOf(t));
  }
  ASSERT_EQ(status(id).samplesDone, 16u);
  data.store->flush();
  const std::string path = data.dir + "/jobs/" + id + "/checkpoint.bin";
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << checkpointBeforeBlocks(bytes);
  }
  Restarted again(data);
  FakeWorkQueue& workers = again.workers;
  Scheduler& restarted = again.scheduler;
  ASSERT_TRUE(restarted.status(id));
  EXPECT_EQ(restarted.status(id)->samplesDone, 16u) << "nothing rendered again";
  std::set<std::pair<uint32_t, uint32_t>> ranges;
  answered.clear();
  for (size_t i = 0; i < workers.dispatched.size(); ++i) {
    const proto::RenderTask t = workers.dispatched[i];
    if (t.job_id() != id || !answered.insert(t.task_id()).second) continue;
    ranges.insert({t.sample_begin(), t.sample_end()});
    workers.deliver(t, valueOf(t));
  }
  ASSERT_EQ(restarted.status(id)->state, JobState::Done);
  EXPECT_EQ(restarted.status(id)->stopReason, "target_error");
  EXPECT_TRUE(ranges.count({16, 32})) << "the passes it was rendered with: 16-32, not 16-24";
  EXPECT_FALSE(ranges.count({16, 24}));
}

TEST_F(SchedulerWithRoomTest, ListIsInSubmissionOrder) {
  const std::string a = submit({{"priority", -3}});
  const std::string b = submit({{"priority", 7}});
  const auto jobs = scheduler.list();
  ASSERT_EQ(jobs.size(), 2u);
  EXPECT_EQ(jobs[0].id, a);
  EXPECT_EQ(jobs[1].id, b);
}

}  // namespace
}  // namespace tessera
