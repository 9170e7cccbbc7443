#pragma once
// The images of a job for GET image.png / image.exr: made from the film the
// job holds while it runs, or from its checkpoint on disk once it has ended
// (the last kResidentEndedFilms read back stay loaded, for the page's
// exposure slider), or black for a job without results. The preview PNG of
// each exposure is encoded once per pass. A done job's EXR is its final
// image.exr, read from disk.
//
// Called with the scheduler's lock held in `lock`; encoding (seconds at
// 4096x4096) and reading a final image happen with it released, so results,
// status and events go on meanwhile.
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "job.h"
#include "job_store.h"

namespace tessera {

class JobImages {
 public:
  explicit JobImages(JobStore& store) : store_(store) {}

  // The film of the job's latest checkpoint; nothing (and a line on stderr)
  // if it cannot be read back.
  std::optional<Film> loadFilm(const Job& job);
  std::vector<unsigned char> previewPng(std::unique_lock<std::mutex>& lock, const std::shared_ptr<Job>& job,
                                        float exposure);
  // samples.png: where the samples went (render/samples_map.h), cached per pass like the preview.
  std::vector<unsigned char> samplesPng(std::unique_lock<std::mutex>& lock, const std::shared_ptr<Job>& job);
  // An EXR of the current mean (the final image once done).
  std::string exr(std::unique_lock<std::mutex>& lock, const std::shared_ptr<Job>& job);

 private:
  const Film& filmForImage(const std::shared_ptr<Job>& job, Film& scratch);

  static constexpr size_t kResidentEndedFilms = 2;
  JobStore& store_;
  std::deque<std::weak_ptr<Job>> residentEndedFilms_;  // most recently loaded last
};

}  // namespace tessera
