#pragma once
// Runs `tessera-worker validate scene|probe FILE` in a child process with a
// time and memory limit and returns its JSON. A file the validator rejects
// becomes a 422 with its message; one that crashes or hangs it, a 422 too:
// the server itself never parses untrusted scene or image bytes.
#include <string>

#include <nlohmann/json.hpp>

namespace tessera {

struct ValidatorOptions {
  std::string workerBinary;
  double timeoutSeconds = 120;
  size_t memoryLimitBytes = size_t(8) << 30;
};

// Throws ServiceError(422) naming `displayName` and the problem.
nlohmann::json validateAsset(const ValidatorOptions& options, const std::string& kind, const std::string& path,
                             const std::string& displayName);

}  // namespace tessera
