#pragma once
// Durable file writes: write to a temporary file beside the target, fsync,
// rename over the target, fsync the folder. A reader sees the old or the new
// file, never a torn one, even after SIGKILL or power loss.
#include <string>

namespace tessera {

void writeFileAtomic(const std::string& path, const std::string& bytes);  // throws std::runtime_error
bool readFile(const std::string& path, std::string& bytes);
void makeDirectories(const std::string& path);
// A file or folder name from a client: no separators, no "..", printable, not empty.
bool isSafeFileName(const std::string& name);

}  // namespace tessera
