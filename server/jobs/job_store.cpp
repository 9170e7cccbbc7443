#include "job_store.h"

#include <cstdio>
#include <cstring>
#include <filesystem>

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

template <class T>
bool take(const std::string& in, size_t& pos, std::vector<T>& v) {
  uint64_t n;
  if (pos + 8 > in.size()) return false;
  std::memcpy(&n, in.data() + pos, 8);
  pos += 8;
  if (n > (in.size() - pos) / sizeof(T)) return false;
  v.resize(size_t(n));
  std::memcpy(v.data(), in.data() + pos, size_t(n) * sizeof(T));
  pos += size_t(n) * sizeof(T);
  return true;
}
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
  writer_.join();  // drains the queue first
}

void JobStore::enqueue(std::function<void()> write) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(write));
  }
  wake_.notify_one();
}

void JobStore::writerLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;
    std::function<void()> write = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
    lock.unlock();
    try {
      write();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "tessera-server: %s\n", e.what());
    }
    lock.lock();
    busy_ = false;
    if (queue_.empty()) drained_.notify_all();
  }
}

void JobStore::flush() {
  std::unique_lock<std::mutex> lock(mutex_);
  drained_.wait(lock, [this] { return queue_.empty() && !busy_; });
}

void JobStore::saveSpec(const Job& job) {
  makeDirectories(dir(job.id));
  nlohmann::json j = job.spec.toJson();
  j["id"] = job.id;
  j["sequence"] = job.sequence;
  writeFileAtomic(dir(job.id) + "/spec.json", j.dump(1));
}

void JobStore::saveState(const Job& job) {
  const nlohmann::json j = {{"state", jobStateName(job.state)}, {"error", job.error}, {"elapsed_s", job.elapsedSeconds()},
                            {"samples_done", job.samplesDone()}, {"duplicates", job.duplicates}};
  const std::string path = dir(job.id) + "/state.json";
  enqueue([path, text = j.dump(1)] { writeFileAtomic(path, text); });
}

void JobStore::saveCheckpoint(const Job& job) {
  std::string out(kMagic, 8);
  append(out, job.film.sums());
  append(out, job.film.sumSquares());
  append(out, job.film.counts());
  append(out, job.tilePasses);
  const uint64_t nf = job.film.nonFinite();
  out.append(reinterpret_cast<const char*>(&nf), 8);
  const std::string path = dir(job.id) + "/checkpoint.bin";
  enqueue([path, bytes = std::move(out), saved = job.samplesSaved, samples = job.samplesDone()] {
    writeFileAtomic(path, bytes);
    saved->store(samples);
  });
  saveState(job);
}

ExrLayers JobStore::imageLayers(const Job& job) {
  ExrLayers layers = job.film.toExr(false);
  layers.metadata["strategy"] = job.spec.strategy;
  layers.metadata["spp"] = std::to_string(job.spec.spp);
  layers.metadata["seed"] = std::to_string(job.spec.seed);
  return layers;
}

void JobStore::saveFinalImage(const Job& job) {
  ExrLayers layers = imageLayers(job);
  const std::string tmp = dir(job.id) + "/image.tmp.exr", final = finalImagePath(job.id);
  enqueue([tmp, final, layers = std::move(layers)] {
    writeExr(tmp, layers);
    fs::rename(tmp, final);
  });
}

std::string JobStore::finalImagePath(const std::string& jobId) const { return dir(jobId) + "/image.exr"; }

std::string JobStore::scratchPath(const std::string& jobId, const std::string& name) const {
  return dir(jobId) + "/" + name;
}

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
    if (readFile(entry.path().string() + "/checkpoint.bin", bytes) && bytes.size() >= 8 &&
        std::memcmp(bytes.data(), kMagic, 8) == 0) {
      size_t pos = 8;
      s.hasCheckpoint = take(bytes, pos, s.sum) && take(bytes, pos, s.sumSq) && take(bytes, pos, s.counts) &&
                        take(bytes, pos, s.tilePasses) && pos + 8 <= bytes.size();
      if (s.hasCheckpoint) std::memcpy(&s.nonFinite, bytes.data() + pos, 8);
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace tessera
