#pragma once
// multipart/form-data bodies (RFC 7578) read from the file an upload was
// streamed into, each part's content written to a file of its own: memory
// stays a fixed buffer whatever the parts' sizes. Malformed bodies throw
// ServiceError 400; a disk that refuses the parts, StorageError.
#include <cstdint>
#include <string>
#include <vector>

namespace tessera {

struct FormFile {
  std::string field, filename;  // from Content-Disposition
  std::string path;             // where its content now is
  uint64_t size = 0;
};

struct MultipartLimits {
  size_t maxParts = 256;
  size_t maxPartHeaderBytes = 16 << 10;
};

// `contentType`: the request's Content-Type header (with its boundary). The
// parts' files are `outDir`/part-0, part-1, ... (the caller owns `outDir`).
std::vector<FormFile> splitMultipartFile(const std::string& contentType, const std::string& bodyPath,
                                         const std::string& outDir, const MultipartLimits& limits = {});

}  // namespace tessera
