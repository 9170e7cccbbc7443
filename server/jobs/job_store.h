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
//
// A checkpoint or final image that cannot be written (a full disk, say)
// stays in memory, and loadFilm reads a checkpoint there, until a write of it
// lands: the scheduler drops an ended job's film once it has handed it over,
// so the failed write would otherwise lose it. The writer tries again after
// 5 s, then at doubling intervals up to 5 minutes, and once more at shutdown;
// not while the disk has no room for it.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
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
  // Removes an ended job's folder (after the writes queued for it) and any
  // write of it the disk refused.
  void remove(const std::string& jobId);
  // When the job's state was last written (its end, for an ended job).
  std::optional<std::filesystem::file_time_type> stateWritten(const std::string& jobId) const;
  // Waits until the write with this ticket (writes are numbered from 1 in
  // queue order) is on disk; 0 waits for nothing.
  void waitFor(uint64_t ticket);

  void saveSpec(const Job& job);
  void saveState(const Job& job);       // state.json
  // checkpoint.bin, then state.json; returns the checkpoint write's ticket (waitFor).
  uint64_t saveCheckpoint(const Job& job);
  void saveFinalImage(const Job& job);  // image.exr
  // The EXR of the job's current mean, with the same attributes as image.exr.
  static ExrLayers imageLayers(const Job& job) { return imageLayers(job, job.film); }
  static ExrLayers imageLayers(const Job& job, const Film& film);
  std::string finalImagePath(const std::string& jobId) const;

  // A job as found on disk at start, without its film: the sums stay on
  // disk until a result or an image request needs them (loadFilm).
  struct Stored {
    std::string id;
    nlohmann::json spec, state;
    bool hasCheckpoint = false;
    // Passes each tile rendered, and its blocks' progress (progress_codec.h;
    // empty from before target-error jobs).
    std::vector<uint32_t> rendered, progress;
    uint64_t nonFinite = 0, samplesAccepted = 0;
    std::vector<double> allowance;  // a target-error job's, once chosen
    // The ends of the job's passes; empty in a checkpoint from before
    // target-error jobs' finer schedule (tiling.h) and per-block decisions,
    // when every job's passes doubled and `progress` was per tile.
    std::vector<uint32_t> passEnds;
  };
  std::vector<Stored> loadAll() const;
  // The film of the job's checkpoint, once the write with ticket `checkpoint`
  // (saveCheckpoint's) has been tried (its bytes kept in memory if it
  // failed); nothing if there is none or it does not match the size.
  // A target-error job's film keeps its rendered sums (`keepRenderedSums`).
  std::optional<Film> loadFilm(const std::string& jobId, int width, int height, uint64_t checkpoint,
                               bool keepRenderedSums);

  // What the disk has refused, for GET /metrics.
  struct Unwritten {
    size_t files = 0;
    uint64_t bytes = 0;
    uint64_t retriesWritten = 0, retriesRefused = 0, retriesWithoutRoom = 0;
  };
  Unwritten unwritten() const;

 private:
  // A checkpoint or a final image the disk refused, kept until a write lands.
  struct KeptWrite {
    std::shared_ptr<const std::string> bytes;
    std::shared_ptr<std::atomic<uint32_t>> saved;  // a checkpoint's job's samplesSaved, set once it lands
    uint32_t samples = 0;
    bool isCheckpoint() const { return saved != nullptr; }
  };
  std::string dir(const std::string& jobId) const { return dataDir_ + "/jobs/" + jobId; }
  uint64_t enqueue(std::function<void()> write);  // returns the write's ticket
  void writerLoop();
  void writeOrKeep(const std::string& path, const KeptWrite& write);  // throws if refused (and keeps it)

  std::string dataDir_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, drained_;
  std::deque<std::function<void()>> queue_;
  std::map<std::string, KeptWrite> unwritten_;  // by path: what the disk refused
  static constexpr std::chrono::seconds kFirstRetry{5}, kLongestRetry{300};
  static constexpr uint64_t kRetryHeadroom = 1 << 20;  // left for the folder, state.json and the rest
  std::chrono::seconds retryAfter_ = kFirstRetry;
  std::chrono::steady_clock::time_point nextRetry_;
  uint64_t retriesWritten_ = 0, retriesRefused_ = 0, retriesWithoutRoom_ = 0;
  bool busy_ = false, stopping_ = false;
  uint64_t enqueued_ = 0, written_ = 0;  // tickets handed out, writes done
  std::thread writer_;
};

}  // namespace tessera
