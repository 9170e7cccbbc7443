#include "asset_cache.h"

#include <httplib.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "content_id.h"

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

}  // namespace

AssetCache::AssetCache(AssetCacheOptions options) : options_(std::move(options)) {
  fs::create_directories(options_.directory);
}

std::string AssetCache::fetch(const std::string& path) const {
  httplib::Client client(options_.serverUrl);
  client.set_connection_timeout(10);
  client.set_read_timeout(300);
  httplib::Headers headers;
  if (!options_.token.empty()) headers.emplace("Authorization", "Bearer " + options_.token);
  auto res = client.Get(path.c_str(), headers);
  if (!res) throw std::runtime_error("cannot reach the server at " + options_.serverUrl + " for " + path);
  if (res->status != 200) throw std::runtime_error("GET " + path + " answered " + std::to_string(res->status));
  return res->body;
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
    fs::last_write_time(complete, fs::file_time_type::clock::now(), ec);  // LRU: touched on use
    return dir + "/" + ref.file_name();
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
  writeFile(staging + "/.complete", "");
  if (fs::exists(dir) && !fs::exists(complete)) fs::remove_all(dir, ec);  // a crashed download
  fs::rename(staging, dir, ec);
  if (ec) fs::remove_all(staging, ec);
  if (!fs::exists(complete)) throw std::runtime_error("cannot store asset " + ref.id() + " in the cache");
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
