#pragma once
// What an upload's images will take once decoded, read from their headers
// without decoding them (PNG, JPEG, Radiance .hdr, .pfm, OpenEXR): a 1 MB
// .glb may hold a PNG that decodes to gigabytes. The asset store refuses a
// scene or probe past its limit before the validator decodes anything, and
// sizes the validator's memory cap from these numbers.
#include <cstdint>
#include <string>
#include <vector>

#include "asset_store.h"

namespace tessera {

// The extension a probe upload is stored with, from its magic bytes (".hdr",
// ".exr", ".pfm"; "" for none of these): it picks the validator's reader.
std::string probeExtension(const std::string& bytes);

// Pixels an image's header declares; 0 if the format is not one of these or
// the header cannot be read (the validator then judges the file).
uint64_t declaredPixels(const std::string& bytes);

// The pixels of every image of a glTF (.glb or .gltf, with the files of a
// multi-file upload), summed. Throws ServiceError 422 for a negative
// byteOffset or byteLength (accessors, bufferViews). A document that does
// not parse counts 0: the validator names its problem.
uint64_t scenePixels(const UploadedFile& main, const std::vector<UploadedFile>& files);

}  // namespace tessera
