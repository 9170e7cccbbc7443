#pragma once
// Reading images (textures, light probes) through OpenImageIO. Readers throw
// InputError with the file name and the problem.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "image_write.h"  // writing lives apart (see there); included for convenience

namespace tessera {

struct FloatImage {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;  // row-major, row 0 at the top, channels interleaved
  float at(int x, int y, int c) const { return pixels[(size_t(y) * width + x) * channels + c]; }
};

// Loads the OpenImageIO module now rather than on the first image read
// (image_reader_module.h); throws InstallationError if it cannot. Long-running
// workers call it at start, so a broken install stops them before they take work.
void loadImageReader();

// Reads the first subimage, mip level 0, as float. `source` names the input in errors.
FloatImage readImageFile(const std::string& path);
// Reads from memory; `nameHint` carries the extension that picks the format (".png").
FloatImage readImageMemory(const std::vector<unsigned char>& bytes, const std::string& nameHint,
                           const std::string& source);

// An image's bytes were produced with this 8-bit encoding (PNG/JPEG textures).
bool isEightBitFormat(const std::string& nameHint);



}  // namespace tessera
