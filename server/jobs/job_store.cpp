#include "job_store.h"
#include "progress_codec.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include "log.h"
#include "render/image_write.h"
#include "storage/files.h"

namespace tessera {

namespace fs = std::filesystem;

namespace {
constexpr char kMagic[8] = {'T', 'S', 'R', 'C', 'K', 'P', 'T', '1'};

template <class T>
void append(std::string& out, const std::vector<T>& v) {
  const uint64_t n = v.size();
  out.append(reinterpret_cast<const char*>(&n), 8);
  out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

// A checkpoint kept in memory, read like the file it failed to become.
class BytesBuffer : public std::streambuf {
 public:
  explicit BytesBuffer(const std::string& bytes) {
    char* base = const_cast<char*>(bytes.data());  // get area only: never written through
    setg(base, base, base + bytes.size());
  }

 protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    const off_type at = dir == std::ios_base::beg ? off : (dir == std::ios_base::cur ? gptr() : egptr()) - eback() + off;
    if (at < 0 || at > egptr() - eback()) return pos_type(off_type(-1));
    setg(eback(), eback() + at, egptr());
    return pos_type(at);
  }
  pos_type seekpos(pos_type at, std::ios_base::openmode which) override {
    return seekoff(off_type(at), std::ios_base::beg, which);
  }
};

void samplesAcceptedField(std::string& out, uint64_t n) { out.append(reinterpret_cast<const char*>(&n), 8); }

// checkpoint.bin: the magic, then sums, squares, counts and tile passes, each
// a uint64 count and the elements, then the non-finite count; since
// target-error jobs, then the blocks' progress (progress_codec.h), the
// rendered sums, the samples accepted and the allowance (none or one a
// half); since the finer schedule, the pass ends. Read in place
// (a film is 52 bytes a pixel: gigabytes for a large image), so that the
// parts not wanted are skipped rather than read.
class CheckpointReader {
 public:
  explicit CheckpointReader(const std::string& path) {
    auto file = std::make_unique<std::filebuf>();
    if (file->open(path, std::ios::in | std::ios::binary)) start(std::move(file));
  }
  // The bytes must outlive the reader.
  explicit CheckpointReader(const std::string* bytes) { start(std::make_unique<BytesBuffer>(*bytes)); }
  template <class T>
  bool take(std::vector<T>* v) {  // null: skip it
    uint64_t n = 0;
    if (!ok_ || !in_.read(reinterpret_cast<char*>(&n), 8)) return ok_ = false;
    const uint64_t at = uint64_t(in_.tellg());
    if (n > (size_ - at) / sizeof(T)) return ok_ = false;
    if (v) {
      v->resize(size_t(n));
      ok_ = bool(in_.read(reinterpret_cast<char*>(v->data()), std::streamsize(n * sizeof(T))));
    } else {
      ok_ = bool(in_.seekg(std::streamoff(at + n * sizeof(T))));
    }
    return ok_;
  }
  bool takeCount(uint64_t& n) { return ok_ = ok_ && bool(in_.read(reinterpret_cast<char*>(&n), 8)); }

 private:
  void start(std::unique_ptr<std::streambuf> buffer) {
    buffer_ = std::move(buffer);
    in_.rdbuf(buffer_.get());
    char magic[8];
    ok_ = in_.read(magic, 8) && std::memcmp(magic, kMagic, 8) == 0;
    if (!ok_) return;
    in_.seekg(0, std::ios::end);
    size_ = uint64_t(in_.tellg());
    in_.seekg(8);
  }

  std::unique_ptr<std::streambuf> buffer_;
  std::istream in_{nullptr};
  uint64_t size_ = 0;
  bool ok_ = false;
};
}  // namespace

JobStore::JobStore(std::string dataDir) : dataDir_(std::move(dataDir)) {
  makeDirectories(dataDir_ + "/jobs");
  writer_ = std::thread([this] { writerLoop(); });
}

JobStore::~JobStore() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  writer_.join();  // drains the queue first, then tries the refused writes once more
  for (const auto& [path, kept] : unwritten_)
    logging::error(path + " was never written: " +
                   (kept.isCheckpoint() ? "the passes since the checkpoint on disk are lost"
                                        : "the image is made from the checkpoint when asked for"));
}

uint64_t JobStore::enqueue(std::function<void()> write) {
  uint64_t ticket;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(write));
    ticket = ++enqueued_;
  }
  wake_.notify_one();
  return ticket;
}

void JobStore::writerLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    auto ready = [this] { return stopping_ || !queue_.empty(); };
    if (unwritten_.empty()) wake_.wait(lock, ready);
    else wake_.wait_until(lock, nextRetry_, ready);
    const bool stop = stopping_ && queue_.empty();
    // Retried when the queue is idle (or at stop): a retry can write for a
    // long time on a nearly full disk, and loadFilm waits behind the queue.
    if (!unwritten_.empty() && (stop || (queue_.empty() && std::chrono::steady_clock::now() >= nextRetry_))) {
      const std::map<std::string, KeptWrite> refused = unwritten_;
      lock.unlock();
      uint64_t written = 0, failed = 0, withoutRoom = 0;
      for (const auto& [path, kept] : refused) {
        // Not tried without room for it: a try would fill the disk to the
        // last byte before failing, and every other write meanwhile with it.
        const std::optional<uint64_t> room = freeBytes(fs::path(path).parent_path().string());
        if (room && *room < kept.bytes->size() + kRetryHeadroom) {
          ++withoutRoom;
          continue;
        }
        try {
          writeOrKeep(path, kept);
          logging::info(path + " written after all");
          ++written;
        } catch (const std::exception&) {  // said when first refused
          ++failed;
        }
      }
      lock.lock();
      retriesWritten_ += written;
      retriesRefused_ += failed;
      retriesWithoutRoom_ += withoutRoom;
      // Each try may write gigabytes to a disk that is still full: wait longer each time.
      retryAfter_ = unwritten_.empty() ? kFirstRetry : std::min(2 * retryAfter_, kLongestRetry);
      nextRetry_ = std::chrono::steady_clock::now() + retryAfter_;
    }
    if (stop) return;
    if (queue_.empty()) continue;
    std::function<void()> write = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    try {
      write();
    } catch (const std::exception& e) {
      logging::error(e.what());
    }
    lock.lock();
    busy_ = false;
    ++written_;
    drained_.notify_all();
  }
}

void JobStore::writeOrKeep(const std::string& path, const KeptWrite& write) {
  try {
    writeFileAtomic(path, *write.bytes);
  } catch (const std::exception& e) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (unwritten_.empty()) nextRetry_ = std::chrono::steady_clock::now() + retryAfter_;
      unwritten_[path] = write;  // the newest: writes of one path are tried in order, in this thread
    }
    throw std::runtime_error(std::string(e.what()) + " (the " + (write.isCheckpoint() ? "checkpoint" : "image") +
                             " stays in memory until a write lands)");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  unwritten_.erase(path);
  if (unwritten_.empty()) retryAfter_ = kFirstRetry;  // the next refusal is tried again soon, too
  if (write.isCheckpoint()) write.saved->store(write.samples);
}

JobStore::Unwritten JobStore::unwritten() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Unwritten u;
  u.files = unwritten_.size();
  for (const auto& [path, kept] : unwritten_) u.bytes += kept.bytes->size();
  u.retriesWritten = retriesWritten_;
  u.retriesRefused = retriesRefused_;
  u.retriesWithoutRoom = retriesWithoutRoom_;
  return u;
}

void JobStore::flush() {
  std::unique_lock<std::mutex> lock(mutex_);
  drained_.wait(lock, [this] { return queue_.empty() && !busy_; });
}

void JobStore::remove(const std::string& jobId) {
  flush();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string prefix = dir(jobId) + "/";
    for (auto it = unwritten_.begin(); it != unwritten_.end();)
      it = it->first.compare(0, prefix.size(), prefix) == 0 ? unwritten_.erase(it) : std::next(it);
  }
  // Out of jobs/ first (a restart must not find half a job), then removed.
  std::error_code ec;
  const std::string gone = dataDir_ + "/tmp/removed-job-" + jobId;
  fs::remove_all(gone, ec);
  fs::rename(dir(jobId), gone, ec);
  if (ec) throw StorageError("cannot remove " + dir(jobId) + ": " + ec.message(), ec.value());
  fs::remove_all(gone, ec);
}

std::optional<fs::file_time_type> JobStore::stateWritten(const std::string& jobId) const {
  std::error_code ec;
  const auto t = fs::last_write_time(dir(jobId) + "/state.json", ec);
  if (ec) return std::nullopt;
  return t;
}

void JobStore::waitFor(uint64_t ticket) {
  std::unique_lock<std::mutex> lock(mutex_);
  drained_.wait(lock, [this, ticket] { return written_ >= ticket; });
}

void JobStore::saveSpec(const Job& job) {
  makeDirectories(dir(job.id));
  nlohmann::json j = job.spec.toJson();
  j["id"] = job.id;
  j["sequence"] = job.sequence;
  try {
    writeFileAtomic(dir(job.id) + "/spec.json", j.dump(1));
  } catch (const StorageError&) {
    std::error_code ec;
    fs::remove_all(dir(job.id), ec);  // the job was not accepted: no empty folder stays behind
    throw;
  }
}

void JobStore::saveState(const Job& job) {
  nlohmann::json j = {{"state", jobStateName(job.state)}, {"error", job.error}, {"elapsed_s", job.elapsedSeconds()},
                      {"samples_done", job.samplesDone()}, {"duplicates", job.duplicates}};
  if (job.state == JobState::Done) j["stop_reason"] = stopReasonName(job.stopReason);
  const std::string path = dir(job.id) + "/state.json";
  enqueue([path, text = j.dump(1)] { writeFileAtomic(path, text); });
}

uint64_t JobStore::saveCheckpoint(const Job& job) {
  std::string out(kMagic, 8);
  append(out, job.film.sums());
  append(out, job.film.sumSquares());
  append(out, job.film.counts());
  std::vector<uint32_t> rendered(job.tileProgress.size());
  for (size_t i = 0; i < rendered.size(); ++i) rendered[i] = job.tileProgress[i].rendered;
  append(out, rendered);
  const uint64_t nf = job.film.nonFinite();
  out.append(reinterpret_cast<const char*>(&nf), 8);
  // Since target-error jobs: each block's halves and estimates (per tile
  // before the pass ends were written), and the rendered sums (empty unless
  // a half can stop apart). A checkpoint from before ends here; its tiles
  // read as every half counting, estimate unknown.
  append(out, encodeBlockProgress(job.tileProgress));
  append(out, job.film.keepsRenderedSums() ? job.film.renderedSums() : std::vector<double>{});
  samplesAcceptedField(out, job.samplesAccepted);
  append(out, job.stopping.allowanceChosen()
                  ? std::vector<double>{job.stopping.allowance[0], job.stopping.allowance[1]}
                  : std::vector<double>{});
  // Since the finer schedule: the pass ends, so that a job keeps the
  // schedule its tiles were rendered with across an upgrade.
  std::vector<uint32_t> ends;
  for (const SampleRange& p : job.passes) ends.push_back(p.end);
  append(out, ends);
  const std::string path = dir(job.id) + "/checkpoint.bin";
  const KeptWrite checkpoint{std::make_shared<const std::string>(std::move(out)), job.samplesSaved, job.samplesDone()};
  const uint64_t ticket = enqueue([this, path, checkpoint] { writeOrKeep(path, checkpoint); });
  saveState(job);
  return ticket;
}

ExrLayers JobStore::imageLayers(const Job& job, const Film& film) {
  ExrLayers layers = film.toExr(false);
  // Where pixels hold different sample counts, the counts are part of the image.
  if (job.adaptive() || job.spec.timeLimitSeconds > 0) {
    layers.sampleCount.assign(film.counts().begin(), film.counts().end());
    if (job.adaptive()) {
      char target[32];
      std::snprintf(target, sizeof target, "%.6g", job.spec.targetError);
      layers.metadata["target_error"] = target;
    }
  }
  if (job.state == JobState::Done) layers.metadata["stop_reason"] = stopReasonName(job.stopReason);
  const double estimate = job.errorEstimate();
  if (estimate >= 0) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", estimate);
    layers.metadata["error_estimate"] = text;
  }
  layers.metadata["strategy"] = job.spec.strategy;
  layers.metadata["spp"] = std::to_string(job.spec.spp);
  layers.metadata["seed"] = std::to_string(job.spec.seed);
  return layers;
}

void JobStore::saveFinalImage(const Job& job) {
  ExrLayers layers = imageLayers(job);
  enqueue([this, path = finalImagePath(job.id), layers = std::move(layers)] {
    writeOrKeep(path, KeptWrite{std::make_shared<const std::string>(encodeExr(layers)), nullptr, 0});
  });
}

std::string JobStore::finalImagePath(const std::string& jobId) const { return dir(jobId) + "/image.exr"; }

std::vector<JobStore::Stored> JobStore::loadAll() const {
  std::vector<Stored> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dataDir_ + "/jobs", ec)) {
    if (!entry.is_directory()) continue;
    Stored s;
    s.id = entry.path().filename().string();
    std::string bytes;
    try {
      if (!readFile(entry.path().string() + "/spec.json", bytes)) continue;
      s.spec = nlohmann::json::parse(bytes);
    } catch (const std::exception&) {
      continue;  // a job whose spec never finished writing was never accepted
    }
    // The first state.json is written behind the spec: a job killed before it
    // landed is still queued.
    try {
      if (readFile(entry.path().string() + "/state.json", bytes)) s.state = nlohmann::json::parse(bytes);
    } catch (const std::exception&) {
    }
    if (!s.state.is_object()) s.state = nlohmann::json::object();
    CheckpointReader checkpoint(entry.path().string() + "/checkpoint.bin");
    s.hasCheckpoint = checkpoint.take<double>(nullptr) && checkpoint.take<double>(nullptr) &&
                      checkpoint.take<uint32_t>(nullptr) && checkpoint.take(&s.rendered) &&
                      checkpoint.takeCount(s.nonFinite);
    // Absent in a checkpoint from before target-error jobs; present, it must hold together.
    if (s.hasCheckpoint && checkpoint.take(&s.progress)) {
      if (!checkpoint.take<double>(nullptr) || !checkpoint.takeCount(s.samplesAccepted) ||
          !checkpoint.take(&s.allowance) || (s.allowance.size() != 0 && s.allowance.size() != 2))
        s.hasCheckpoint = false;
      for (double a : s.allowance)
        if (!(a >= 0.0)) s.hasCheckpoint = false;
      // Absent from before the finer schedule (the reader fails at the end).
      if (s.hasCheckpoint && !checkpoint.take(&s.passEnds)) s.passEnds.clear();
    }
    if (!s.hasCheckpoint) s.rendered.clear(), s.progress.clear();
    out.push_back(std::move(s));
  }
  return out;
}

std::optional<Film> JobStore::loadFilm(const std::string& jobId, int width, int height, uint64_t checkpoint,
                                       bool keepRenderedSums) {
  // Only that write: waiting for the whole queue would also wait for the
  // final EXR that follows a done job's last checkpoint (seconds, at 4096x4096).
  waitFor(checkpoint);
  const std::string path = dir(jobId) + "/checkpoint.bin";
  std::shared_ptr<const std::string> kept;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = unwritten_.find(path);
    if (it != unwritten_.end()) kept = it->second.bytes;
  }
  CheckpointReader reader = kept ? CheckpointReader(kept.get()) : CheckpointReader(path);
  std::vector<double> sum, sumSq, renderedSum;
  std::vector<uint32_t> counts;
  uint64_t nonFinite = 0;
  if (!(reader.take(&sum) && reader.take(&sumSq) && reader.take(&counts) && reader.take<uint32_t>(nullptr) &&
        reader.takeCount(nonFinite)))
    return std::nullopt;
  // A checkpoint from before target-error jobs ends here.
  if (reader.take<uint32_t>(nullptr)) reader.take(&renderedSum);
  // A target-error job's checkpoint always has them: without, its halves cannot go on.
  if (keepRenderedSums && renderedSum.empty()) return std::nullopt;
  if (!keepRenderedSums) renderedSum.clear();
  try {
    return Film(width, height, std::move(sum), std::move(sumSq), std::move(counts), nonFinite, std::move(renderedSum));
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
}

}  // namespace tessera
