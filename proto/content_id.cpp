#include "content_id.h"

#include <algorithm>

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

}  // namespace tessera
