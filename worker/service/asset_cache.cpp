#include "asset_cache.h"
#include "log.h"

#include <httplib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "content_id.h"
#include "render/errors.h"
#include "server_get.h"

namespace tessera {

namespace fs = std::filesystem;

namespace {

bool isPlainName(const std::string& n) {
  return !n.empty() && n.find('/') == std::string::npos && n.find('\\') == std::string::npos && n.find("..") == std::string::npos;
}

void writeFile(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".part." + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  fs::rename(tmp, path);
}

// Whether the files of a cache entry hash to `id`: those .complete lists (one
// name a line), or, in an entry of an older worker with an empty .complete,
// all the others.
bool matchesId(const std::string& dir, const std::string& id) {
  std::vector<std::string> names;
  {
    std::ifstream list(dir + "/.complete");
    for (std::string line; std::getline(list, line);)
      if (isPlainName(line)) names.push_back(line);
  }
  std::error_code ec;
  if (names.empty())
    for (const auto& entry : fs::directory_iterator(dir, ec))
      if (entry.is_regular_file() && entry.path().filename() != ".complete")
        names.push_back(entry.path().filename().string());
  std::vector<NamedBytes> files;
  for (const std::string& name : names) {
    std::ifstream in(dir + "/" + name, std::ios::binary);
    if (!in) return false;
    files.push_back({name, std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>())});
  }
  return !ec && !files.empty() && contentId(files) == id;
}

}  // namespace

AssetCache::AssetCache(AssetCacheOptions options) : options_(std::move(options)) {
  // Writable now, or the worker stops here: it would otherwise take tasks
  // and fail every job whose assets it has not cached yet (a container's
  // volume owned by root, the user not).
  const std::string probe = options_.directory + "/.writable." + std::to_string(::getpid());
  try {
    fs::create_directories(options_.directory);
    std::ofstream out(probe, std::ios::binary);
    if (!(out << "ok") || !(out.close(), out)) throw std::runtime_error(std::strerror(errno));
  } catch (const std::exception& e) {
    std::error_code ignored;
    fs::remove(probe, ignored);
    throw ConfigurationError("cannot write to the cache folder " + options_.directory + " (" + e.what() +
                             "): give --cache a folder this user can write");
  }
  std::error_code ignored;
  fs::remove(probe, ignored);
}

httplib::Result AssetCache::get(const std::string& path, int connectSeconds, int readSeconds) const {
  return serverGet(options_.serverUrl, options_.token, path, connectSeconds, readSeconds);
}

std::string AssetCache::fetch(const std::string& path) const {
  const httplib::Result res = get(path, 10, 300);
  if (!res) throw std::runtime_error("cannot reach the server at " + options_.serverUrl + " for " + path);
  if (res->status != 200) throw std::runtime_error("GET " + path + " answered " + std::to_string(res->status));
  return res->body;
}

void AssetCache::checkAccess() const {
  const httplib::Result res = get("/api/v1/workers", 5, 10);
  if (!res) {
    // The server may come up after its workers: that is not a mistake.
    logging::warn("the server at " + options_.serverUrl + " does not answer yet");
    return;
  }
  requireTokenAccepted(options_.serverUrl, res);
}

std::string AssetCache::pathFor(const proto::AssetRef& ref) {
  std::lock_guard<std::mutex> lock(mutex_);
  const bool scene = ref.kind() == proto::AssetRef::SCENE;
  if (ref.id().size() != 64 || !std::all_of(ref.id().begin(), ref.id().end(), ::isxdigit))
    throw std::runtime_error("bad asset id '" + ref.id() + "'");
  const std::string dir = options_.directory + "/" + (scene ? "scene-" : "probe-") + ref.id();
  const std::string complete = dir + "/.complete";
  std::error_code ec;
  if (fs::exists(complete)) {
    // Checked against its id once per process: a cached file changed on disk
    // (by hand, or a bad disk) would otherwise render wrong pixels in a job
    // marked done. A mismatch is dropped and downloaded again.
    if (verified_.count(dir) || matchesId(dir, ref.id())) {
      verified_.insert(dir);
      fs::last_write_time(complete, fs::file_time_type::clock::now(), ec);  // LRU: touched on use
      return dir + "/" + ref.file_name();
    }
    logging::warn("cached asset does not match its id; downloading it again", {{"asset", ref.id()}});
    fs::remove_all(dir, ec);
  }

  std::vector<NamedBytes> files;
  if (scene) {
    const nlohmann::json info = nlohmann::json::parse(fetch("/api/v1/scenes/" + ref.id()));
    for (const std::string& name : info.value("files", std::vector<std::string>{ref.file_name()})) {
      if (!isPlainName(name)) throw std::runtime_error("the server named a bad file '" + name + "'");
      files.push_back({name, fetch("/api/v1/scenes/" + ref.id() + "/files/" + name)});
    }
  } else {
    files.push_back({ref.file_name(), fetch("/api/v1/probes/" + ref.id() + "/data")});
  }
  ++downloads_;
  if (contentId(files) != ref.id()) throw std::runtime_error("downloaded asset " + ref.id() + " does not match its id");
  // Several workers may share the cache folder: build the entry in a folder of
  // our own, then rename it into place in one step. If another process got
  // there first, its complete copy is used and ours dropped.
  const std::string staging = dir + ".staging." + std::to_string(getpid());
  fs::remove_all(staging, ec);
  fs::create_directories(staging);
  for (const NamedBytes& f : files) writeFile(staging + "/" + f.name, f.bytes);
  std::string list;
  for (const NamedBytes& f : files) list += f.name + "\n";
  writeFile(staging + "/.complete", list);  // the entry's files, for the check on later use
  if (fs::exists(dir) && !fs::exists(complete)) fs::remove_all(dir, ec);  // a crashed download
  fs::rename(staging, dir, ec);
  if (ec) fs::remove_all(staging, ec);
  if (!fs::exists(complete)) throw std::runtime_error("cannot store asset " + ref.id() + " in the cache");
  verified_.insert(dir);
  evict(dir);
  return dir + "/" + ref.file_name();
}

void AssetCache::evict(const std::string& keep) {
  struct Entry {
    fs::path dir;
    fs::file_time_type used;
    uint64_t bytes;
  };
  std::vector<Entry> entries;
  uint64_t total = 0;
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(options_.directory, ec)) {
    if (!d.is_directory() || d.path().string().find(".staging.") != std::string::npos) continue;
    uint64_t bytes = 0;
    for (const auto& f : fs::recursive_directory_iterator(d.path(), ec))
      if (f.is_regular_file()) bytes += f.file_size(ec);
    entries.push_back({d.path(), fs::last_write_time(d.path() / ".complete", ec), bytes});
    total += bytes;
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.used < b.used; });
  for (const Entry& e : entries) {
    if (total <= options_.maxBytes) break;
    if (fs::equivalent(e.dir, fs::path(keep), ec)) continue;
    fs::remove_all(e.dir, ec);
    total -= e.bytes;
  }
}

}  // namespace tessera
