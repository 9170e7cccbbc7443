#pragma once
// What an upload's images will take once decoded, read from their headers
// without decoding them (PNG, JPEG, Radiance .hdr, .pfm, OpenEXR): a 1 MB
// .glb may hold a PNG that decodes to gigabytes. The asset store refuses a
// scene or probe past its limit before the validator decodes anything, and
// sizes the validator's memory cap from these numbers.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "asset_store.h"

namespace tessera {

// The extension a probe upload is stored with, from its magic bytes (".hdr",
// ".exr", ".pfm"; "" for none of these): it picks the validator's reader.
std::string probeExtension(const std::string& bytes);

// Pixels an image's header declares; 0 if the format is not one of these or
// the header cannot be read (the validator then judges the file).
uint64_t declaredPixels(const std::string& bytes);

// The JSON of a scene's main file (all of a .gltf, a .glb's JSON chunk),
// read without the binary payload. A .gltf or JSON chunk past
// kMaxGltfJsonBytes is refused (422): the server holds what it parses.
constexpr uint64_t kMaxGltfJsonBytes = uint64_t(64) << 20;
struct GltfHeader {
  nlohmann::json doc;
  bool parsed = false;  // false: not a glTF the server can read (the validator says why)
  bool glb = false;
  uint64_t binOffset = 0, binLength = 0;  // a .glb's BIN chunk in the file
};
GltfHeader readGltfHeader(const UploadedFile& main);

// The pixels of every image of a glTF (.glb or .gltf, with the files of a
// multi-file upload), summed, read from the images' first bytes only.
// Throws ServiceError 422 for a negative byteOffset or byteLength
// (accessors, bufferViews). A document that does not parse counts 0.
uint64_t scenePixels(const GltfHeader& header, const UploadedFile& main, const std::vector<UploadedFile>& files);

// The uploaded files that no buffers[].uri or images[].uri of the main file
// names: stored, they would cost the quota and never be read.
std::vector<std::string> unreferencedFiles(const GltfHeader& header, const UploadedFile& main,
                                           const std::vector<UploadedFile>& files);

}  // namespace tessera
