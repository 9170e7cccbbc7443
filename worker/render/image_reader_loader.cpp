// The worker's image reader: libtessera_image_io.so (OpenImageIO), loaded
// with dlopen on the first image read (image_reader_module.h says why).
// tessera-validate links builtin_image_reader.cpp in its place.
#include <dlfcn.h>
#include <limits.h>
#include <unistd.h>

#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include "errors.h"
#include "image_reader_module.h"

namespace tessera {

namespace {

// "" when /proc/self/exe cannot be read.
std::string executableDirectory() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "";
  const std::string path(buf, size_t(n));
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

// Where the module is looked for: $TESSERA_IMAGE_IO_MODULE alone when it is
// set (a path: never looked up on the system's library path), else the lib/
// folder beside the executable's bin/ (BUILD/lib, /opt/tessera/lib), then
// beside the executable itself.
std::vector<std::string> moduleCandidates() {
  if (const char* env = std::getenv("TESSERA_IMAGE_IO_MODULE"); env && *env) {
    const std::string path(env);
    return {path.find('/') == std::string::npos ? "./" + path : path};
  }
  const std::string dir = executableDirectory();
  if (dir.empty()) return {};
  return {dir + "/../lib/" + kImageReaderModuleFile, dir + "/" + kImageReaderModuleFile};
}

bool matchesThisBuild(const ImageReaderModule& m) {
  return m.resultSize == sizeof(ImageReadResult) && m.imageSize == sizeof(FloatImage) &&
         m.stringSize == sizeof(std::string) && m.readFile && m.readMemory;
}

}  // namespace

const ImageReaderModule& imageReaderModule() {
  static const ImageReaderModule* module = nullptr;
  static std::string failure;
  static std::once_flag once;
  std::call_once(once, [] {
    const std::vector<std::string> candidates = moduleCandidates();
    std::string tried = candidates.empty() ? " nothing (cannot read /proc/self/exe to find the executable's folder)" : "";
    for (const std::string& path : candidates) {
      void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        tried += std::string(tried.empty() ? " " : "; ") + dlerror();  // names the path
        continue;
      }
      using Entry = const ImageReaderModule* (*)();
      const auto entry = reinterpret_cast<Entry>(dlsym(handle, kImageReaderModuleSymbol));
      const ImageReaderModule* m = entry ? entry() : nullptr;
      if (m && matchesThisBuild(*m)) {
        module = m;
        return;  // stays loaded for the life of the process
      }
      tried += std::string(tried.empty() ? " " : "; ") + path + (entry ? ": built from another version of Tessera" : std::string(": has no ") + kImageReaderModuleSymbol);
      dlclose(handle);
    }
    failure = std::string("cannot load ") + kImageReaderModuleFile +
              ", which reads images (keep it in the lib/ folder beside bin/, or name it in TESSERA_IMAGE_IO_MODULE); tried:" + tried;
  });
  if (!module) throw InstallationError(failure);
  return *module;
}

}  // namespace tessera
