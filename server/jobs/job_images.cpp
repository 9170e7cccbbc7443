#include "job_images.h"

#include <algorithm>
#include <cstdio>

#include "log.h"
#include "render/image_write.h"
#include "render/samples_map.h"
#include "storage/files.h"

namespace tessera {

std::optional<Film> JobImages::loadFilm(const Job& job) {
  std::optional<Film> film = store_.loadFilm(job.id, job.spec.width, job.spec.height, job.checkpointTicket,
                                                   // An ended job's film only makes images: no rendered sums.
                                                   job.adaptive() && !isTerminal(job.state));
  if (!film) logging::error("its checkpoint cannot be read back", {{"job", job.id}});
  return film;
}

const Film& JobImages::filmForImage(const std::shared_ptr<Job>& job, Film& scratch) {
  if (job->film.width() > 0) return job->film;
  std::optional<Film> saved = job->filmOnDisk ? loadFilm(*job) : std::nullopt;
  if (!saved) {
    scratch = Film(job->spec.width, job->spec.height);  // no results (or none readable): black
    return scratch;
  }
  if (!isTerminal(job->state)) {  // a resumed job before its next result: not kept for this
    scratch = std::move(*saved);
    return scratch;
  }
  job->film = std::move(*saved);
  // A purged job is gone from the scheduler: its slot is free.
  residentEndedFilms_.erase(std::remove_if(residentEndedFilms_.begin(), residentEndedFilms_.end(),
                                           [](const std::weak_ptr<Job>& j) { return j.expired(); }),
                            residentEndedFilms_.end());
  residentEndedFilms_.push_back(job);
  while (residentEndedFilms_.size() > kResidentEndedFilms) {
    const std::shared_ptr<Job> old = residentEndedFilms_.front().lock();
    residentEndedFilms_.pop_front();
    if (old && old != job && isTerminal(old->state)) old->film = Film();
  }
  return job->film;
}

std::vector<unsigned char> JobImages::previewPng(std::unique_lock<std::mutex>& lock, const std::shared_ptr<Job>& job,
                                                 float exposure) {
  if (job->previewPass != job->passesComplete) {
    job->previewPngs.clear();
    job->previewPass = job->passesComplete;
  }
  char key[32];
  std::snprintf(key, sizeof key, "%.3f", exposure);
  auto cached = job->previewPngs.find(key);
  if (cached != job->previewPngs.end()) return cached->second;
  Film scratch;
  const Film& film = filmForImage(job, scratch);
  const int width = film.width(), height = film.height();
  const std::vector<float> mean = film.mean();
  const uint32_t pass = job->previewPass;
  lock.unlock();
  std::vector<unsigned char> png = encodePng(width, height, mean, exposure);
  lock.lock();
  if (job->previewPass == pass) {
    if (job->previewPngs.size() > 8) job->previewPngs.clear();
    job->previewPngs[key] = png;
  }
  return png;
}

std::vector<unsigned char> JobImages::samplesPng(std::unique_lock<std::mutex>& lock, const std::shared_ptr<Job>& job) {
  if (job->previewPass != job->passesComplete) {
    job->previewPngs.clear();
    job->previewPass = job->passesComplete;
  }
  const std::string key = "samples";
  auto cached = job->previewPngs.find(key);
  if (cached != job->previewPngs.end()) return cached->second;
  Film scratch;
  const Film& film = filmForImage(job, scratch);
  const int width = film.width(), height = film.height();
  const std::vector<float> map = samplesHeatMap(film, job->spec.spp);
  const uint32_t pass = job->previewPass;
  lock.unlock();
  std::vector<unsigned char> png = encodePng(width, height, map, 0.0f);
  lock.lock();
  if (job->previewPass == pass) {
    if (job->previewPngs.size() > 8) job->previewPngs.clear();
    job->previewPngs[key] = png;
  }
  return png;
}

std::string JobImages::exr(std::unique_lock<std::mutex>& lock, const std::shared_ptr<Job>& job) {
  if (job->state == JobState::Done) {
    // A large job's image is hundreds of megabytes. The file is renamed into
    // place whole, so it is there entirely or not yet.
    lock.unlock();
    std::string bytes;
    const bool read = readFile(store_.finalImagePath(job->id), bytes);
    lock.lock();
    if (read) return bytes;
    // Not written yet (or the disk refused it): made from the film.
  }
  Film scratch;
  ExrLayers layers = JobStore::imageLayers(*job, filmForImage(job, scratch));
  lock.unlock();
  std::string bytes = encodeExr(layers);
  lock.lock();
  return bytes;
}

}  // namespace tessera
