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

  // Block by block (in parallel: the allocation's pilot and a target-error
  // job's decisions are per block), only the live ones.
  TileResult tile;
  arena_.execute([&] { tile = renderLiveBlocks(*scene, camera, settings, rect, samples, task.live_blocks(), &canceled); });
  if (canceled.load()) return false;

  result.Clear();
  result.set_task_id(task.task_id());
  result.set_job_id(task.job_id());
  result.set_pass_index(task.pass_index());
  result.set_tile_index(task.tile_index());
  result.set_live_blocks(task.live_blocks());
  result.set_sample_begin(task.sample_begin());
  result.set_sample_end(task.sample_end());
  const std::vector<double>& sum = tile.sum;
  const std::vector<double>& sumSquares = tile.sumSquares;
  const uint64_t nonFinite = tile.nonFinite, paths = tile.counters.paths;
  const uint64_t rays = tile.counters.rays.intersect + tile.counters.rays.occluded;
  *result.mutable_sum() = {sum.begin(), sum.end()};
  *result.mutable_sum_squares() = {sumSquares.begin(), sumSquares.end()};
  result.set_non_finite(nonFinite);
  result.set_paths(paths);
  result.set_rays(rays);
  result.set_render_seconds(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return true;
}

}  // namespace tessera
