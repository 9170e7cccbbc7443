#pragma once
// The content id of an uploaded asset: the hex SHA-256 of its bytes, or for
// a multi-file scene of (name, NUL, size, NUL, bytes) over its files sorted by
// name. The server names assets by it; farm workers verify downloads with it.
#include <string>
#include <vector>

namespace tessera {

struct NamedBytes {
  std::string name, bytes;
};

std::string contentId(std::vector<NamedBytes> files);

// The same id for files on disk, read through a fixed buffer (uploads too
// large to hold); throws std::runtime_error if one cannot be read.
struct NamedFile {
  std::string name, path;
};
std::string contentIdOfFiles(std::vector<NamedFile> files);

}  // namespace tessera
