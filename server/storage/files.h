#pragma once
// Durable file writes: write to a temporary file beside the target, fsync,
// rename over the target, fsync the folder. A reader sees the old or the new
// file, never a torn one, even after SIGKILL or power loss.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace tessera {

// The disk refused a write: `error` is the errno (ENOSPC, EROFS, EDQUOT, EIO...).
// The HTTP layer answers it with 507, whatever the request was.
class StorageError : public std::runtime_error {
 public:
  StorageError(const std::string& what, int error) : std::runtime_error(what), error_(error) {}
  int error() const { return error_; }

 private:
  int error_;
};

void writeFileAtomic(const std::string& path, const std::string& bytes);  // throws StorageError
bool readFile(const std::string& path, std::string& bytes);
// Up to `length` bytes from `offset` (fewer at the file's end); false if it cannot be read.
bool readFileRange(const std::string& path, uint64_t offset, size_t length, std::string& bytes);
void makeDirectories(const std::string& path);  // throws StorageError
// Bytes this process may still write on the file system of `dir` (root may
// use the reserved blocks too); nothing if it cannot tell.
std::optional<uint64_t> freeBytes(const std::string& dir);
// A file or folder name from a client: no separators, no "..", printable, not empty.
bool isSafeFileName(const std::string& name);

// A new folder under `parent`, removed with what it holds when this goes
// (an upload's parts, whatever way the request ends).
class TempFolder {
 public:
  explicit TempFolder(const std::string& parent);  // throws StorageError
  ~TempFolder();
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace tessera
