#pragma once
// Renders RenderTask messages into TaskResult messages with the render core:
// the same renderTile the offline renderer uses, its rows spread over the
// worker's threads. Loaded scenes are cached by (scene, probe settings).
#include <tbb/task_arena.h>

#include <atomic>
#include <functional>
#include <list>
#include <memory>
#include <string>

#include "render/scene.h"
#include "tessera.pb.h"

namespace tessera {

class TaskRunner {
 public:
  // `resolve` maps an asset reference to a local file path (it may download).
  TaskRunner(std::function<std::string(const proto::AssetRef&)> resolve, int threads);

  // Throws InputError when the task's assets cannot be loaded. Returns false
  // (and no result) if `canceled` became true while rendering.
  bool run(const proto::RenderTask& task, const std::atomic<bool>& canceled, proto::TaskResult& result);

  int threads() const { return threads_; }

 private:
  std::shared_ptr<const Scene> sceneFor(const proto::RenderTask& task);
  // Runs load on the asset's local path; its input errors name the asset by id and file name instead.
  void loadAsset(const proto::AssetRef& ref, const std::function<void(const std::string&)>& load);

  std::function<std::string(const proto::AssetRef&)> resolve_;
  int threads_;
  tbb::task_arena arena_;
  std::list<std::pair<std::string, std::shared_ptr<const Scene>>> cache_;  // most recent first
};

}  // namespace tessera
