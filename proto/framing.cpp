#include "framing.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>

namespace tessera {

namespace {

bool writeAll(int fd, const char* data, size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    data += w;
    n -= size_t(w);
  }
  return true;
}

// 1: read all, 0: clean EOF before any byte, -1: error or EOF mid-way.
int readAll(int fd, char* data, size_t n) {
  size_t got = 0;
  while (got < n) {
    const ssize_t r = ::read(fd, data + got, n - got);
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) return got == 0 ? 0 : -1;
    if (r < 0) return -1;
    got += size_t(r);
  }
  return 1;
}

}  // namespace

bool writeFrame(int fd, const google::protobuf::MessageLite& message) {
  std::string bytes;
  if (!message.SerializeToString(&bytes) || bytes.size() > kMaxFrameBytes) return false;
  const uint32_t n = uint32_t(bytes.size());
  const unsigned char header[4] = {uint8_t(n), uint8_t(n >> 8), uint8_t(n >> 16), uint8_t(n >> 24)};
  std::string frame(reinterpret_cast<const char*>(header), 4);
  frame += bytes;
  return writeAll(fd, frame.data(), frame.size());
}

bool readFrame(int fd, google::protobuf::MessageLite& message, std::string* error) {
  unsigned char header[4];
  const int h = readAll(fd, reinterpret_cast<char*>(header), 4);
  if (h <= 0) {
    if (h < 0 && error) *error = "truncated frame header";
    return false;
  }
  const uint32_t n = uint32_t(header[0]) | uint32_t(header[1]) << 8 | uint32_t(header[2]) << 16 | uint32_t(header[3]) << 24;
  if (n > kMaxFrameBytes) {
    if (error) *error = "frame too large";
    return false;
  }
  // Grown as the bytes arrive: a length that claims more than the peer
  // sends costs what it sent, not the 256 MiB it may claim.
  std::string bytes;
  constexpr size_t kChunk = 1 << 20;
  while (bytes.size() < n) {
    const size_t at = bytes.size(), want = std::min<size_t>(kChunk, n - at);
    bytes.resize(at + want);
    if (readAll(fd, bytes.data() + at, want) != 1) {
      if (error) *error = "truncated frame";
      return false;
    }
  }
  if (!message.ParseFromString(bytes)) {
    if (error) *error = "malformed message";
    return false;
  }
  return true;
}

}  // namespace tessera
