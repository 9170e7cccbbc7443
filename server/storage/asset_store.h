#pragma once
// Content-addressed scenes and probes under DATA/scenes/<id>/ and
// DATA/probes/<id>/ (id = SHA-256 of the uploaded bytes). Every upload is
// parsed and validated in full (in a child process, see validator.h) before
// it is stored; a bad one stores nothing.
#include <cstdint>
#include <mutex>
#include <optional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "validator.h"

namespace tessera {

// An uploaded file as the HTTP layer left it on disk, under DATA/tmp: the
// store moves it into the asset's folder (or leaves it to be removed).
struct UploadedFile {
  std::string name;  // a plain file name (checked)
  std::string path;
  uint64_t size = 0;
};

struct SceneInfo {
  std::string id, fileName;
  size_t triangles = 0, emitters = 0, cameras = 0;
  std::vector<std::string> warnings;
  std::vector<std::string> files;  // every stored file of the scene (the main one included)
  nlohmann::json toJson() const;
};

struct ProbeInfo {
  std::string id, fileName;
  int width = 0, height = 0;
  std::string mapping;
  // At intensity 1; absent (0, empty) for probes stored by an older server.
  double brightestTexel = 0.0;
  std::map<std::string, double> luminanceIntegral;  // by mapping, those its size allows
  nlohmann::json toJson() const;
};

class AssetStore {
 public:
  AssetStore(std::string dataDir, ValidatorOptions validator);

  // One .glb / self-contained .gltf, or a .gltf with the files it names
  // (and no others). Throws ServiceError (400 / 422) naming the problem.
  // Reads the files through fixed buffers: memory does not grow with them.
  SceneInfo putScene(const std::vector<UploadedFile>& files);
  ProbeInfo putProbe(const UploadedFile& file);
  // Where the HTTP layer puts uploads as they arrive (same disk: moved, not copied).
  std::string uploadDir() const { return dataDir_ + "/tmp"; }

  std::optional<SceneInfo> scene(const std::string& id) const;
  std::optional<ProbeInfo> probe(const std::string& id) const;
  // Where the stored main file is (the .glb/.gltf or the probe image), and
  // one stored file of a multi-file scene (as listed in SceneInfo::files).
  std::optional<std::string> scenePath(const std::string& id) const;
  std::optional<std::string> probePath(const std::string& id) const;
  std::optional<std::string> sceneFilePath(const std::string& id, const std::string& name) const;

  // Removes a stored scene or probe (its folder); false if there is none.
  // Whether a job still needs it is the caller's question (the API's 409).
  bool removeScene(const std::string& id);
  bool removeProbe(const std::string& id);

  const std::string& dataDir() const { return dataDir_; }

 private:
  std::string dataDir_;
  ValidatorOptions validator_;
  mutable std::mutex mutex_;
};

bool isAssetId(const std::string& id);  // 64 lowercase hex digits

}  // namespace tessera
