// Differential: tessera-validate's decoders (worker/render/decode/) against
// the worker's OpenImageIO module on the same bytes. Any image one accepts
// and the other refuses, or that they decode to different sizes or bits, is
// a finding: the server would accept uploads no worker can read, or report
// statistics the workers would not see. The seeds: the probe fuzzer's, and
// small textures from tests/images/make_parity_images.py
// (corpus/fuzz_image_parity).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "render/builtin_image_reader.h"
#include "render/image_magic.h"
#include "render/image_reader_module.h"
#include "storage/declared_size.h"

namespace {
// As fuzz_probe_reader: the server sizes what it stores from the header
// first; here at most 256x256 is decoded, for speed.
constexpr uint64_t kDecodePixels = 1 << 16;

const char* hint(tessera::ImageFormat f) {
  switch (f) {
    case tessera::ImageFormat::Png: return "image.png";
    case tessera::ImageFormat::Jpeg: return "image.jpg";
    case tessera::ImageFormat::Radiance: return "probe.hdr";
    case tessera::ImageFormat::Pfm: return "probe.pfm";
    default: return "probe.exr";
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const tessera::ImageFormat format = tessera::imageFormatByMagic(text);
  const uint64_t declared = tessera::declaredPixels(text);
  if (format == tessera::ImageFormat::Unknown || declared == 0 || declared > kDecodePixels) return 0;
  const std::vector<unsigned char> bytes(data, data + size);
  const tessera::ImageReadResult a = tessera::imageReaderModule().readMemory(bytes, hint(format));
  const tessera::ImageReadResult b = tessera::builtinImageReader().readMemory(bytes, hint(format));
  if (a.error.empty() != b.error.empty()) {
    std::fprintf(stderr, "OpenImageIO: %s; tessera-validate: %s\n", a.error.empty() ? "decoded" : a.error.c_str(),
                 b.error.empty() ? "decoded" : b.error.c_str());
    std::abort();
  }
  if (!a.error.empty()) return 0;
  if (a.image.width != b.image.width || a.image.height != b.image.height || a.image.channels != b.image.channels ||
      a.image.pixels.size() != b.image.pixels.size() ||
      std::memcmp(a.image.pixels.data(), b.image.pixels.data(), a.image.pixels.size() * sizeof(float)) != 0) {
    std::fprintf(stderr, "the readers decode %dx%dx%d and %dx%dx%d, or different bits\n", a.image.width,
                 a.image.height, a.image.channels, b.image.width, b.image.height, b.image.channels);
    std::abort();
  }
  return 0;
}
