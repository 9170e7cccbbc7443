#include "image_io.h"

#include <dlfcn.h>
#include <limits.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

#include "errors.h"
#include "image_reader_module.h"

namespace tessera {

namespace {

std::string executableDirectory() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  std::string path(buf, size_t(n));
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

// Where the module is looked for: $TESSERA_IMAGE_IO_MODULE alone when it is
// set, else the lib/ folder beside the executable's bin/ (BUILD/lib,
// /opt/tessera/lib), then beside the executable itself.
std::vector<std::string> moduleCandidates() {
  if (const char* env = std::getenv("TESSERA_IMAGE_IO_MODULE"); env && *env) return {env};
  std::vector<std::string> c;
  const std::string dir = executableDirectory();
  c.push_back(dir + "/../lib/" + kImageReaderModuleFile);
  c.push_back(dir + "/" + kImageReaderModuleFile);
  return c;
}

const ImageReaderModule& imageReader() {
  static const ImageReaderModule* module = nullptr;
  static std::string failure;
  static std::once_flag once;
  std::call_once(once, [] {
    std::string tried;
    for (const std::string& path : moduleCandidates()) {
      void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        tried += "\n  " + path + ": " + dlerror();
        continue;
      }
      using Entry = const ImageReaderModule* (*)();
      if (auto entry = reinterpret_cast<Entry>(dlsym(handle, kImageReaderModuleSymbol))) {
        module = entry();
        return;  // stays loaded for the life of the process
      }
      tried += "\n  " + path + ": no " + kImageReaderModuleSymbol;
      dlclose(handle);
    }
    failure = std::string("cannot load ") + kImageReaderModuleFile + ", which reads images (install it in the lib/ folder beside bin/, or name it in TESSERA_IMAGE_IO_MODULE); tried:" + tried;
  });
  if (!module) throw std::runtime_error(failure);
  return *module;
}

FloatImage orThrow(ImageReadResult r, const std::string& source) {
  if (!r.error.empty()) throw InputError(source, r.error);
  return std::move(r.image);
}

}  // namespace

FloatImage readImageFile(const std::string& path) { return orThrow(imageReader().readFile(path), path); }

FloatImage readImageMemory(const std::vector<unsigned char>& bytes, const std::string& nameHint,
                           const std::string& source) {
  return orThrow(imageReader().readMemory(bytes, nameHint), source);
}

bool isEightBitFormat(const std::string& nameHint) {
  const size_t dot = nameHint.rfind('.'), slash = nameHint.rfind('/');
  const bool hasExtension = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  std::string ext = hasExtension ? nameHint.substr(dot) : std::string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

}  // namespace tessera
