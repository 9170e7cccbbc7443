#include "asset_store.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <atomic>
#include <filesystem>

#include "declared_size.h"
#include "files.h"
#include "service_error.h"
#include "content_id.h"
#include "sha256.h"

namespace tessera {

namespace fs = std::filesystem;

nlohmann::json SceneInfo::toJson() const {
  return {{"id", id}, {"file", fileName}, {"triangles", triangles}, {"emitters", emitters}, {"cameras", cameras},
          {"warnings", warnings}, {"files", files}};
}

nlohmann::json ProbeInfo::toJson() const {
  nlohmann::json j = {{"id", id}, {"file", fileName}, {"width", width}, {"height", height}, {"mapping", mapping}};
  if (!luminanceIntegral.empty()) {
    j["brightest_texel"] = brightestTexel;
    j["luminance_integral"] = luminanceIntegral;
  }
  return j;
}

bool isAssetId(const std::string& id) {
  return id.size() == 64 && std::all_of(id.begin(), id.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

AssetStore::AssetStore(std::string dataDir, ValidatorOptions validator)
    : dataDir_(std::move(dataDir)), validator_(std::move(validator)) {
  makeDirectories(dataDir_ + "/scenes");
  makeDirectories(dataDir_ + "/probes");
  makeDirectories(dataDir_ + "/tmp");
  // What a server killed during an upload left there: nobody will finish it.
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dataDir_ + "/tmp", ec)) fs::remove_all(entry.path(), ec);
}

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), ::tolower);
  return s;
}

std::string uniqueTempDir(const std::string& dataDir) {
  static std::atomic<unsigned> counter{0};
  const std::string dir = dataDir + "/tmp/upload-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
  fs::remove_all(dir);
  makeDirectories(dir);
  return dir;
}

// Moves a validated temporary folder to its final content-addressed place.
void publish(const std::string& tmp, const std::string& finalDir) {
  std::error_code ec;
  if (fs::exists(finalDir)) {
    fs::remove_all(tmp, ec);
    return;
  }
  fs::rename(tmp, finalDir, ec);
  if (ec) {
    fs::remove_all(tmp, ec);
    if (!fs::exists(finalDir)) throw StorageError("cannot store asset in " + finalDir + ": " + ec.message(), ec.value());
  }
}

template <class Info>
std::optional<Info> readInfo(const std::string& path, Info (*fromJson)(const nlohmann::json&)) {
  std::string bytes;
  if (!readFile(path, bytes)) return std::nullopt;
  try {
    return fromJson(nlohmann::json::parse(bytes));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

SceneInfo sceneFromJson(const nlohmann::json& j) {
  SceneInfo s;
  s.id = j.at("id");
  s.fileName = j.at("file");
  s.triangles = j.at("triangles");
  s.emitters = j.at("emitters");
  s.cameras = j.at("cameras");
  s.warnings = j.at("warnings").get<std::vector<std::string>>();
  s.files = j.value("files", std::vector<std::string>{s.fileName});
  return s;
}

ProbeInfo probeFromJson(const nlohmann::json& j) {
  ProbeInfo p;
  p.id = j.at("id");
  p.fileName = j.at("file");
  p.width = j.at("width");
  p.height = j.at("height");
  p.mapping = j.at("mapping");
  p.brightestTexel = j.value("brightest_texel", 0.0);
  p.luminanceIntegral = j.value("luminance_integral", std::map<std::string, double>{});
  return p;
}

// Headers the probe readers' declared sizes need: an EXR's attributes come
// first, within this much.
constexpr size_t kProbeHeaderBytes = 1 << 20;

std::string idOf(const std::vector<NamedFile>& files) {
  try {
    return contentIdOfFiles(files);
  } catch (const std::exception& e) {
    throw StorageError(std::string("cannot read an upload back: ") + e.what(), EIO);
  }
}

// Moves an upload's file into the asset's temporary folder under its name.
void moveInto(const UploadedFile& f, const std::string& dir) {
  std::error_code ec;
  fs::rename(f.path, dir + "/" + f.name, ec);
  if (ec) throw StorageError("cannot move the upload " + f.path + " into " + dir + ": " + ec.message(), ec.value());
}

}  // namespace

SceneInfo AssetStore::putScene(const std::vector<UploadedFile>& files) {
  if (files.empty()) throw badRequest("no scene file in the request");
  std::vector<UploadedFile> sorted = files;
  std::sort(sorted.begin(), sorted.end(), [](const UploadedFile& a, const UploadedFile& b) { return a.name < b.name; });
  const UploadedFile* main = nullptr;
  std::vector<NamedFile> named;
  for (size_t i = 0; i < sorted.size(); ++i) {
    const UploadedFile& f = sorted[i];
    if (!isSafeFileName(f.name))
      throw badRequest("file name '" + f.name + "' is not allowed (no paths, separators or '..')");
    if (i > 0 && sorted[i - 1].name == f.name) throw badRequest("file '" + f.name + "' is uploaded twice");
    const std::string ext = lower(fs::path(f.name).extension().string());
    if (ext == ".glb" || ext == ".gltf") {
      if (main) throw badRequest("more than one .gltf/.glb file in the upload");
      main = &f;
    }
    if (f.name == "meta.json") throw badRequest("'meta.json' is a reserved file name");
    named.push_back({f.name, f.path});
  }
  if (!main) throw badRequest("the upload has no .gltf or .glb file");
  const GltfHeader header = readGltfHeader(*main);
  const std::vector<std::string> unreferenced = unreferencedFiles(header, *main, sorted);
  if (!unreferenced.empty()) {
    std::string list;
    for (const std::string& name : unreferenced) list += (list.empty() ? "'" : ", '") + name + "'";
    throw unprocessable(main->name + " names no file " + list +
                        " (its buffers[].uri and images[].uri): upload only the files the scene uses");
  }
  // Before anything is decoded: what the images will take (a 1 MB .glb may
  // hold a PNG of gigabytes), and the validator's memory from that.
  const uint64_t pixels = scenePixels(header, *main, sorted);
  if (pixels > validator_.maxScenePixels)
    throw unprocessable(main->name + ": its images decode to " + std::to_string(pixels / 1000000) +
                        " megapixels in total, more than the server's limit of " +
                        std::to_string(validator_.maxScenePixels / 1000000) + " (--max-texture-megapixels)");
  uint64_t uploadBytes = 0;
  for (const UploadedFile& f : sorted) uploadBytes += f.size;
  ValidatorOptions validator = validator_;
  validator.memoryLimitBytes = validationMemoryLimit(validator_, size_t(uploadBytes), pixels);
  const std::string id = idOf(named);
  if (auto existing = scene(id)) return *existing;

  const std::string tmp = uniqueTempDir(dataDir_);
  try {
    for (const UploadedFile& f : sorted) moveInto(f, tmp);
    const nlohmann::json stats = validateAsset(validator, "scene", tmp + "/" + main->name, main->name);
    SceneInfo info;
    info.id = id;
    info.fileName = main->name;
    info.triangles = stats.at("triangles");
    info.emitters = stats.at("emitters");
    info.cameras = stats.at("cameras");
    info.warnings = stats.at("warnings").get<std::vector<std::string>>();
    for (const UploadedFile& f : sorted) info.files.push_back(f.name);
    writeFileAtomic(tmp + "/meta.json", info.toJson().dump(1));
    std::lock_guard<std::mutex> lock(mutex_);
    publish(tmp, dataDir_ + "/scenes/" + id);
    return info;
  } catch (...) {
    fs::remove_all(tmp);
    throw;
  }
}

ProbeInfo AssetStore::putProbe(const UploadedFile& file) {
  if (file.size == 0) throw badRequest("empty probe upload");
  std::string head;
  readFileRange(file.path, 0, kProbeHeaderBytes, head);
  const std::string ext = probeExtension(head);
  if (ext.empty()) throw unprocessable("the probe is not a Radiance .hdr, OpenEXR .exr or .pfm file");
  const uint64_t pixels = declaredPixels(head);
  if (pixels > validator_.maxProbePixels)
    throw unprocessable("probe" + ext + ": its header declares " + std::to_string(pixels / 1000000) +
                        " megapixels, more than the server's limit of " +
                        std::to_string(validator_.maxProbePixels / 1000000) + " (--max-probe-megapixels)");
  ValidatorOptions validator = validator_;
  validator.memoryLimitBytes = validationMemoryLimit(validator_, size_t(file.size), pixels);
  const std::string id = idOf({{"probe", file.path}});
  if (auto existing = probe(id)) return *existing;
  const std::string tmp = uniqueTempDir(dataDir_);
  const std::string name = "probe" + ext;
  try {
    moveInto({name, file.path, file.size}, tmp);
    const nlohmann::json stats = validateAsset(validator, "probe", tmp + "/" + name, name);
    ProbeInfo info;
    info.id = id;
    info.fileName = name;
    info.width = stats.at("width");
    info.height = stats.at("height");
    info.mapping = stats.at("mapping");
    info.brightestTexel = stats.value("brightest_texel", 0.0);
    info.luminanceIntegral = stats.value("luminance_integral", std::map<std::string, double>{});
    writeFileAtomic(tmp + "/meta.json", info.toJson().dump(1));
    std::lock_guard<std::mutex> lock(mutex_);
    publish(tmp, dataDir_ + "/probes/" + id);
    return info;
  } catch (...) {
    fs::remove_all(tmp);
    throw;
  }
}

std::optional<SceneInfo> AssetStore::scene(const std::string& id) const {
  if (!isAssetId(id)) return std::nullopt;
  return readInfo<SceneInfo>(dataDir_ + "/scenes/" + id + "/meta.json", &sceneFromJson);
}

std::optional<ProbeInfo> AssetStore::probe(const std::string& id) const {
  if (!isAssetId(id)) return std::nullopt;
  return readInfo<ProbeInfo>(dataDir_ + "/probes/" + id + "/meta.json", &probeFromJson);
}

std::optional<std::string> AssetStore::scenePath(const std::string& id) const {
  auto info = scene(id);
  if (!info) return std::nullopt;
  return dataDir_ + "/scenes/" + id + "/" + info->fileName;
}

std::optional<std::string> AssetStore::sceneFilePath(const std::string& id, const std::string& name) const {
  auto info = scene(id);
  if (!info || std::find(info->files.begin(), info->files.end(), name) == info->files.end()) return std::nullopt;
  return dataDir_ + "/scenes/" + id + "/" + name;
}

std::optional<std::string> AssetStore::probePath(const std::string& id) const {
  auto info = probe(id);
  if (!info) return std::nullopt;
  return dataDir_ + "/probes/" + id + "/" + info->fileName;
}

namespace {
bool removeAsset(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir + "/meta.json", ec)) return false;
  // Renamed away first, so that no reader sees half a folder, then removed.
  const std::string gone = dir + ".removed";
  fs::remove_all(gone, ec);
  fs::rename(dir, gone, ec);
  if (ec) throw StorageError("cannot remove " + dir + ": " + ec.message(), ec.value());
  fs::remove_all(gone, ec);
  return true;
}
}  // namespace

bool AssetStore::removeScene(const std::string& id) {
  if (!isAssetId(id)) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  return removeAsset(dataDir_ + "/scenes/" + id);
}

bool AssetStore::removeProbe(const std::string& id) {
  if (!isAssetId(id)) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  return removeAsset(dataDir_ + "/probes/" + id);
}

}  // namespace tessera
