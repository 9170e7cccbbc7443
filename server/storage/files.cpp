#include "files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>

#include <filesystem>
#include <stdexcept>

namespace tessera {

namespace {
// Closes the descriptor and removes the half-written temporary file, so that
// a failed write (a full disk, typically) does not leave it there to fill
// the disk further.
[[noreturn]] void abandon(int fd, const std::string& tmp, const std::string& what) {
  const int error = errno;  // before close and unlink can change it
  if (fd >= 0) ::close(fd);
  ::unlink(tmp.c_str());
  throw StorageError(what + " " + tmp + ": " + std::strerror(error), error);
}
}  // namespace

void writeFileAtomic(const std::string& path, const std::string& bytes) {
  // Unique per write, so that two writes of one path never share (or remove) a temporary file.
  static std::atomic<uint64_t> writes{0};
  const std::string tmp = path + ".tmp." + std::to_string(getpid()) + "." + std::to_string(writes++);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw StorageError("cannot write " + tmp + ": " + std::strerror(errno), errno);
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w == 0) errno = ENOSPC;  // write(2) made no progress without saying why
    if (w <= 0) abandon(fd, tmp, "cannot write");
    done += size_t(w);
  }
  if (::fsync(fd) != 0) abandon(fd, tmp, "cannot sync");
  if (::close(fd) != 0) abandon(-1, tmp, "cannot sync");
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    throw StorageError("cannot rename " + tmp + " to " + path + ": " + std::strerror(error), error);
  }
  const std::string dir = std::filesystem::path(path).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

bool readFileRange(const std::string& path, uint64_t offset, size_t length, std::string& bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  std::string out(length, '\0');
  size_t got = 0;
  while (got < length) {
    const ssize_t n = ::pread(fd, &out[got], length - got, off_t(offset + got));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      ::close(fd);
      return false;
    }
    if (n == 0) break;
    got += size_t(n);
  }
  ::close(fd);
  out.resize(got);
  bytes = std::move(out);
  return true;
}

bool readFile(const std::string& path, std::string& bytes) {
  // Only a file read to its end counts: a folder in its place, or a read
  // error half way, is no file rather than an empty or a short one. Pipes
  // count (a token file may be `<(...)` or /dev/stdin).
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat st;
  if (::fstat(fd, &st) != 0 || S_ISDIR(st.st_mode)) {
    ::close(fd);
    return false;
  }
  std::string out;
  if (S_ISREG(st.st_mode)) out.reserve(size_t(st.st_size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      ::close(fd);
      return false;
    }
    if (n == 0) break;
    out.append(buffer, size_t(n));
  }
  ::close(fd);
  bytes = std::move(out);
  return true;
}

void makeDirectories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw StorageError("cannot make " + path + ": " + ec.message(), ec.value());
}

std::optional<uint64_t> freeBytes(const std::string& dir) {
  struct statvfs fs;
  if (::statvfs(dir.c_str(), &fs) != 0) return std::nullopt;
  return uint64_t(::geteuid() == 0 ? fs.f_bfree : fs.f_bavail) * fs.f_frsize;
}

bool isSafeFileName(const std::string& name) {
  if (name.empty() || name.size() > 200 || name == "." || name == "..") return false;
  for (unsigned char c : name)
    if (c == '/' || c == '\\' || c < 0x20 || c == 0x7f || c == ':') return false;
  return name.find("..") == std::string::npos;
}

TempFolder::TempFolder(const std::string& parent) {
  static std::atomic<unsigned> counter{0};
  path_ = parent + "/parts-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
  makeDirectories(path_);
}

TempFolder::~TempFolder() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace tessera
