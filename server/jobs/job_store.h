#pragma once
// Jobs on disk under DATA/jobs/<id>/: spec.json (as accepted), state.json and
// checkpoint.bin (the film and per-tile pass counts, written at pass
// boundaries), image.exr once done. Every write is atomic (write, fsync,
// rename), so a SIGKILL leaves the previous checkpoint intact.
//
// saveSpec writes before it returns (a 201 means the job is on disk). The
// others take a snapshot of the job and leave the writing (a fsync of a film
// is tens of milliseconds) to one background thread, in order, so the
// scheduler keeps handing out work meanwhile.
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "job.h"

namespace tessera {

class JobStore {
 public:
  explicit JobStore(std::string dataDir);
  ~JobStore();
  // Waits until every queued write is on disk.
  void flush();

  void saveSpec(const Job& job);
  void saveState(const Job& job);       // state.json
  void saveCheckpoint(const Job& job);  // checkpoint.bin, then state.json
  void saveFinalImage(const Job& job);  // image.exr
  // The EXR of the job's current mean, with the same attributes as image.exr.
  static ExrLayers imageLayers(const Job& job) { return imageLayers(job, job.film); }
  static ExrLayers imageLayers(const Job& job, const Film& film);
  std::string finalImagePath(const std::string& jobId) const;
  std::string scratchPath(const std::string& jobId, const std::string& name) const;

  // A job as found on disk at start, without its film: the sums stay on
  // disk until a result or an image request needs them (loadFilm).
  struct Stored {
    std::string id;
    nlohmann::json spec, state;
    bool hasCheckpoint = false;
    std::vector<uint32_t> tilePasses;
    uint64_t nonFinite = 0;
  };
  std::vector<Stored> loadAll() const;
  // The film of the job's latest checkpoint (after the writes queued so far
  // have landed); nothing if there is none or it does not match the size.
  std::optional<Film> loadFilm(const std::string& jobId, int width, int height);

 private:
  std::string dir(const std::string& jobId) const { return dataDir_ + "/jobs/" + jobId; }
  void enqueue(std::function<void()> write);
  void writerLoop();

  std::string dataDir_;
  std::mutex mutex_;
  std::condition_variable wake_, drained_;
  std::deque<std::function<void()>> queue_;
  bool busy_ = false, stopping_ = false;
  std::thread writer_;
};

}  // namespace tessera
