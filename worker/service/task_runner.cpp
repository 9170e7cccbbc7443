#include "task_runner.h"

#include "render/technique_allocation.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <thread>

#include "render/errors.h"
#include "render/gltf_loader.h"
#include "render/render.h"
#include "render/scene_builder.h"
#include "render/technique_allocation.h"
#include "render_task.h"

namespace tessera {

namespace {
constexpr size_t kCachedScenes = 2;

std::string cacheKey(const proto::RenderTask& t) {
  std::string key = t.scene().id() + "|" + t.light_units();
  if (t.has_probe())
    key += "|" + t.probe().probe().id() + "|" + t.probe().mapping() + "|" + std::to_string(t.probe().rotation_deg()) +
           "|" + std::to_string(t.probe().intensity()) +
           // The environment's tables depend on it (environmentOptionsFromTask).
           (misCompensationFromTask(t) ? "|mis-compensation" : "");
  return key;
}
}  // namespace

TaskRunner::TaskRunner(std::function<std::string(const proto::AssetRef&)> resolve, int threads)
    : resolve_(std::move(resolve)),
      threads_(threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()))),
      arena_(threads_) {}

void TaskRunner::loadAsset(const proto::AssetRef& ref, const std::function<void(const std::string&)>& load) {
  const std::string path = resolve_(ref);
  try {
    load(path);
  } catch (const InputError& e) {
    // The job's error reaches its client: it names the asset as they
    // uploaded it, not the folder this worker keeps it in.
    const std::string name = std::string(ref.kind() == proto::AssetRef::PROBE ? "probe " : "scene ") + ref.id() +
                             " (" + ref.file_name() + ")";
    throw InputError("", renamingLocalPath(e.what(), path, name));
  }
}

std::shared_ptr<const Scene> TaskRunner::sceneFor(const proto::RenderTask& task) {
  const std::string key = cacheKey(task);
  for (auto it = cache_.begin(); it != cache_.end(); ++it)
    if (it->first == key) {
      cache_.splice(cache_.begin(), cache_, it);
      return cache_.front().second;
    }
  SceneBuilder builder;
  loadAsset(task.scene(), [&](const std::string& path) { loadGltfFile(path, builder, gltfOptionsFromTask(task)); });
  if (task.has_probe())
    loadAsset(task.probe().probe(), [&](const std::string& path) {
      builder.setEnvironment(Environment::load(path, environmentOptionsFromTask(task)));
    });
  std::shared_ptr<const Scene> scene = builder.build();
  cache_.emplace_front(key, scene);
  if (cache_.size() > kCachedScenes) cache_.pop_back();
  return scene;
}

bool TaskRunner::run(const proto::RenderTask& task, const std::atomic<bool>& canceled, proto::TaskResult& result) {
  const auto start = std::chrono::steady_clock::now();
  const std::shared_ptr<const Scene> scene = sceneFor(task);
  const RenderSettings settings = settingsFromTask(task);
  const TileRect rect = rectFromTask(task);
  const SampleRange samples{task.sample_begin(), task.sample_end()};
  const Camera camera = cameraFor(*scene, settings);

  // Sub-tasks of the allocation's pixel blocks (technique_allocation.h),
  // which share a decision and are otherwise independent: the bits are
  // those of renderTile(rect).
  std::vector<TileRect> parts;
  constexpr int b = kAllocationBlock;
  for (int y = rect.y0; y < rect.y1; y = (y / b + 1) * b)
    for (int x = rect.x0; x < rect.x1; x = (x / b + 1) * b)
      parts.push_back(TileRect{x, y, std::min(rect.x1, (x / b + 1) * b), std::min(rect.y1, (y / b + 1) * b)});
  std::vector<TileResult> partResults(parts.size());
  arena_.execute([&] {
    tbb::parallel_for(size_t(0), parts.size(), [&](size_t i) {
      if (canceled.load(std::memory_order_relaxed)) return;
      partResults[i] = renderTile(*scene, camera, settings, parts[i], samples);
    });
  });
  if (canceled.load()) return false;

  result.Clear();
  result.set_task_id(task.task_id());
  result.set_job_id(task.job_id());
  result.set_pass_index(task.pass_index());
  result.set_tile_index(task.tile_index());
  // The parts' pixels back in the tile's row-major order.
  std::vector<double> sum(rect.pixelCount() * 3), sumSquares(sum.size());
  uint64_t nonFinite = 0, paths = 0, rays = 0;
  for (size_t i = 0; i < parts.size(); ++i) {
    const TileRect& part = parts[i];
    const TileResult& r = partResults[i];
    for (int y = part.y0; y < part.y1; ++y)
      for (int x = part.x0; x < part.x1; ++x) {
        const size_t from = (size_t(y - part.y0) * size_t(part.width()) + size_t(x - part.x0)) * 3;
        const size_t to = (size_t(y - rect.y0) * size_t(rect.width()) + size_t(x - rect.x0)) * 3;
        for (int k = 0; k < 3; ++k) {
          sum[to + size_t(k)] = r.sum[from + size_t(k)];
          sumSquares[to + size_t(k)] = r.sumSquares[from + size_t(k)];
        }
      }
    nonFinite += r.nonFinite;
    paths += r.counters.paths;
    rays += r.counters.rays.intersect + r.counters.rays.occluded;
  }
  *result.mutable_sum() = {sum.begin(), sum.end()};
  *result.mutable_sum_squares() = {sumSquares.begin(), sumSquares.end()};
  result.set_non_finite(nonFinite);
  result.set_paths(paths);
  result.set_rays(rays);
  result.set_render_seconds(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return true;
}

}  // namespace tessera
