#pragma once
// Runs `tessera-validate scene|probe FILE` in a child process with a
// time and memory limit and returns its JSON. A file the validator rejects
// becomes a 422 with its message; one that crashes or hangs it, a 422 too:
// the server itself never parses untrusted scene or image bytes.
#include <string>

#include <nlohmann/json.hpp>

namespace tessera {

struct ValidatorOptions {
  // tessera-validate, beside tessera-server unless --validator names another:
  // the validation code of `tessera-worker validate` without Embree or
  // OpenImageIO, so that the server's image carries neither.
  std::string validatorBinary;
  double timeoutSeconds = 120;
  size_t memoryLimitBytes = size_t(8) << 30;  // the most; each file gets less, from its declared sizes
  // Refused before validation (422): the pixels a scene's images declare in
  // total (--max-texture-megapixels), and a probe's (--max-probe-megapixels).
  uint64_t maxScenePixels = uint64_t(256) * 1000000;
  uint64_t maxProbePixels = uint64_t(64) * 1000000;
};

// The validator's memory cap for a file of `bytes` whose images declare
// `pixels`: 1 GiB, 16 bytes per byte of the file and 40 per pixel, at most
// options.memoryLimitBytes.
size_t validationMemoryLimit(const ValidatorOptions& options, size_t bytes, uint64_t pixels);

// Throws ServiceError(422) naming `displayName` and the problem.
nlohmann::json validateAsset(const ValidatorOptions& options, const std::string& kind, const std::string& path,
                             const std::string& displayName);

}  // namespace tessera
