// The pipe between the server and its workers (proto/framing.h): the bytes
// become a stream that readFrame decodes frame by frame, as each side reads
// the other's messages. A frame read is written back and must read the same.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "framing.h"
#include "tessera.pb.h"

namespace {

// A file in memory, so that readFrame reads it through read(2) as it reads a pipe.
int memoryFile(const uint8_t* data, size_t size) {
  const int fd = memfd_create("fuzz-frames", 0);
  if (fd < 0) std::abort();
  if (size > 0 && ::write(fd, data, size) != ssize_t(size)) std::abort();
  lseek(fd, 0, SEEK_SET);
  return fd;
}

template <typename Message>
void readAll(const uint8_t* data, size_t size) {
  const int fd = memoryFile(data, size);
  Message m;
  std::string error;
  while (tessera::readFrame(fd, m, &error)) {
    const int echo = memfd_create("fuzz-echo", 0);
    if (!tessera::writeFrame(echo, m)) std::abort();
    lseek(echo, 0, SEEK_SET);
    Message back;
    if (!tessera::readFrame(echo, back) || back.SerializeAsString() != m.SerializeAsString()) std::abort();
    close(echo);
    m.Clear();
  }
  close(fd);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The first byte picks the direction: the worker reads ServerToWorker, the server WorkerToServer.
  if (size == 0) return 0;
  if (data[0] & 1)
    readAll<tessera::proto::ServerToWorker>(data + 1, size - 1);
  else
    readAll<tessera::proto::WorkerToServer>(data + 1, size - 1);
  return 0;
}
