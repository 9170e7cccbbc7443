#pragma once
// A farm worker's on-disk cache of scenes and probes fetched from the server
// by content id (GET /api/v1/scenes/{id}, .../files/{name}, /probes/{id}/data),
// verified against the id, and evicted least-recently-used beyond a size
// limit. An asset still cached is never downloaded again, unless a file of
// it changed on disk (each process checks an entry once before using it).
#include <httplib.h>

#include <cstdint>
#include <mutex>
#include <set>
#include <string>

#include "tessera.pb.h"

namespace tessera {

struct AssetCacheOptions {
  std::string serverUrl;  // http://host:port
  std::string token;      // bearer token, may be empty
  std::string directory;
  uint64_t maxBytes = uint64_t(4) << 30;
};

class AssetCache {
 public:
  explicit AssetCache(AssetCacheOptions options);
  // The local path of the asset's main file; downloads it first if needed.
  // Throws std::runtime_error (unreachable server, hash mismatch, 404).
  std::string pathFor(const proto::AssetRef& ref);

  uint64_t downloads() const { return downloads_; }
  // Asks the server once whether it takes this worker's token. Throws
  // ConfigurationError if it refuses it (a worker that would fail every job
  // it touched); an unreachable server is only reported.
  void checkAccess() const;

 private:
  // GET path on the server, with the token if there is one.
  httplib::Result get(const std::string& path, int connectSeconds, int readSeconds) const;
  std::string fetch(const std::string& path) const;
  void evict(const std::string& keep);

  AssetCacheOptions options_;
  std::mutex mutex_;
  uint64_t downloads_ = 0;
  std::set<std::string> verified_;  // entries checked against their id by this process
};

}  // namespace tessera
