#include "content_id.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

#include "sha256.h"

namespace tessera {

std::string contentId(std::vector<NamedBytes> files) {
  std::sort(files.begin(), files.end(), [](const NamedBytes& a, const NamedBytes& b) { return a.name < b.name; });
  Sha256 hash;
  for (const NamedBytes& f : files) {
    if (files.size() > 1) {
      hash.update(f.name);
      hash.update("\0", 1);
      hash.update(std::to_string(f.bytes.size()));
      hash.update("\0", 1);
    }
    hash.update(f.bytes);
  }
  return hash.hexDigest();
}

std::string contentIdOfFiles(std::vector<NamedFile> files) {
  std::sort(files.begin(), files.end(), [](const NamedFile& a, const NamedFile& b) { return a.name < b.name; });
  Sha256 hash;
  std::vector<char> buffer(1 << 20);
  for (const NamedFile& f : files) {
    std::unique_ptr<FILE, int (*)(FILE*)> in(std::fopen(f.path.c_str(), "rb"), &std::fclose);
    if (!in || std::fseek(in.get(), 0, SEEK_END) != 0) throw std::runtime_error("cannot read " + f.path);
    const long size = std::ftell(in.get());
    std::rewind(in.get());
    if (files.size() > 1) {
      hash.update(f.name);
      hash.update("\0", 1);
      hash.update(std::to_string(size));
      hash.update("\0", 1);
    }
    long left = size;
    while (left > 0) {
      const size_t got = std::fread(buffer.data(), 1, buffer.size(), in.get());
      if (got == 0) throw std::runtime_error("cannot read " + f.path);
      hash.update(buffer.data(), got);
      left -= long(got);
    }
  }
  return hash.hexDigest();
}

}  // namespace tessera
