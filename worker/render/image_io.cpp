#include "image_io.h"

#include <algorithm>
#include <stdexcept>

#include "errors.h"
#include "image_reader_module.h"

namespace tessera {

namespace {

FloatImage orThrow(ImageReadResult r, const std::string& source) {
  if (!r.error.empty()) throw InputError(source, r.error);
  return std::move(r.image);
}

}  // namespace

void loadImageReader() { imageReaderModule(); }

FloatImage readImageFile(const std::string& path) { return orThrow(imageReaderModule().readFile(path), path); }

FloatImage readImageMemory(const std::vector<unsigned char>& bytes, const std::string& nameHint,
                           const std::string& source) {
  return orThrow(imageReaderModule().readMemory(bytes, nameHint), source);
}

bool isEightBitFormat(const std::string& nameHint) {
  const size_t dot = nameHint.rfind('.'), slash = nameHint.rfind('/');
  const bool hasExtension = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  std::string ext = hasExtension ? nameHint.substr(dot) : std::string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

}  // namespace tessera
