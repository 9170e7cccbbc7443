// A probe upload as the service reads it: the server's own header reader
// (declaredPixels, in the server's process) and its limit, then the
// validator's probe path (worker/validate/asset_statistics.cpp, tessera-validate's decoders): the image
// decoded and an Environment built from it in the mapping its size implies.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "render/environment.h"
#include "render/errors.h"
#include "render/image_io.h"
#include "storage/declared_size.h"

namespace {
// The server's --max-probe-megapixels is 64. Here a probe of 256x256 at
// most is decoded: the same code as for a large one, at some hundred inputs
// a second rather than a few (the header reader still sees every size).
constexpr uint64_t kDecodePixels = 1 << 16;
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string ext = tessera::probeExtension(text);
  const uint64_t declared = tessera::declaredPixels(text);
  // The server refuses what it cannot name or size (0: the validator's
  // memory cap alone would stand between such a file and the decoder).
  if (ext.empty() || declared == 0 || declared > kDecodePixels) return 0;
  try {
    tessera::FloatImage image = tessera::readImageMemory(std::vector<unsigned char>(data, data + size), "probe" + ext, "probe" + ext);
    // The limit holds only if the decoder reads no more than the header declared.
    if (uint64_t(image.width) * uint64_t(image.height) > declared) std::abort();
    const tessera::Environment env(std::move(image), tessera::EnvironmentOptions{}, "probe" + ext);
    (void)env.integratedLuminance();
  } catch (const tessera::InputError&) {
  }
  return 0;
}
