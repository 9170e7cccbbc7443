#pragma once
// The boundary between the render core and libtessera_image_io.so, the module
// that reads images through OpenImageIO. OpenImageIO drags in some 260 shared
// libraries whose symbol binding costs every process 0.2 s at start-up (60%
// of it in the dynamic linker): the render core loads the module on the
// first image it reads, so a scene without textures or probe, the server's
// validation children and most tests never pay for it.
//
// Both sides are built together by one compiler, so C++ types cross the
// boundary; exceptions do not (errors come back as text).
#include <cstddef>
#include <string>
#include <vector>

#include "image_io.h"

namespace tessera {

struct ImageReadResult {
  FloatImage image;
  std::string error;  // empty: success
};

// The one size check both readers make before decoding: "" when an image of
// that header may be decoded, else why not (the worker's OpenImageIO module
// and tessera-validate's own decoders must refuse the same files).
inline std::string imageSizeProblem(long long width, long long height, long long channels, long long depth = 1) {
  if (width <= 0 || height <= 0 || channels <= 0) return "image has no pixels";
  if (width * height > (1LL << 28) || depth > 1)
    return "image too large (" + std::to_string(width) + "x" + std::to_string(height) + ")";
  return "";
}

// The reader the render core's image_io.cpp calls: the OpenImageIO module
// loaded with dlopen (image_reader_loader.cpp, in the worker) or the
// validator's own decoders (builtin_image_reader.cpp, in tessera-validate).
// Which one is a link-time choice: each binary links exactly one definition.
// Throws InstallationError if it cannot be had.
struct ImageReaderModule;
const ImageReaderModule& imageReaderModule();

struct ImageReaderModule {
  // The layout this side was built with: a module from another build (an
  // upgrade in place under a running worker) is refused, not trusted.
  size_t resultSize, imageSize, stringSize;
  ImageReadResult (*readFile)(const std::string& path);
  ImageReadResult (*readMemory)(const std::vector<unsigned char>& bytes, const std::string& nameHint);
};

}  // namespace tessera

// The module's one exported symbol; its name carries the interface version
// (bump it when ImageReaderModule changes).
extern "C" const tessera::ImageReaderModule* tessera_image_reader_module_v1();
constexpr const char* kImageReaderModuleSymbol = "tessera_image_reader_module_v1";
constexpr const char* kImageReaderModuleFile = "libtessera_image_io.so";
