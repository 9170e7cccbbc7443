#pragma once
// SHA-256 (FIPS 180-4): content ids of uploaded assets.
#include <cstddef>
#include <cstdint>
#include <string>

namespace tessera {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, size_t n);
  void update(const std::string& s) { update(s.data(), s.size()); }
  std::string hexDigest();  // finishes the hash

 private:
  void block(const uint8_t* p);
  uint32_t h_[8];
  uint8_t buffer_[64];
  size_t bufferLen_ = 0;
  uint64_t totalBytes_ = 0;
};

std::string sha256Hex(const std::string& bytes);

}  // namespace tessera
