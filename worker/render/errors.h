#pragma once
// Bad user input (a file, a flag, a probe) is an InputError: the CLI prints it
// as one line naming the file and exits 2; the server answers it with a 4xx.
#include <stdexcept>
#include <string>

namespace tessera {

class InputError : public std::runtime_error {
 public:
  InputError(const std::string& source, const std::string& problem)
      : std::runtime_error(source.empty() ? oneLine(problem) : oneLine(source) + ": " + oneLine(problem)),
        source_(oneLine(source)), problem_(oneLine(problem)) {}
  const std::string& source() const { return source_; }
  const std::string& problem() const { return problem_; }

 private:
  // The CLI's contract is one line: libraries' messages (OpenImageIO's,
  // tinygltf's) can hold several.
  static std::string oneLine(std::string text) {
    const size_t first = text.find_first_not_of("\r\n");
    if (first == std::string::npos) return "";
    text = text.substr(first, text.find_last_not_of("\r\n") - first + 1);
    for (size_t at; (at = text.find_first_of("\r\n")) != std::string::npos;)
      text.replace(at, text.find_first_not_of("\r\n", at) - at, "; ");  // a run of line breaks: one "; "
    return text;
  }

  std::string source_, problem_;
};

// A part of Tessera itself is missing or does not match (the image reader
// module): not the user's input. The CLI exits 3 on it, and the server's
// validator answers 500 rather than rejecting the upload.
class InstallationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// A setting of this machine Tessera cannot honour (TESSERA_EMBREE_ISA): also
// exit 3 and a 500, reported as a configuration error.
class ConfigurationError : public InstallationError {
 public:
  using InstallationError::InstallationError;
};
constexpr int kExitInstallationError = 3;

// An error's text with a file's local path replaced by the name its user
// knows it by, and any other mention of that file's folder dropped: the
// server's and workers' folders are not the client's business.
inline std::string renamingLocalPath(std::string message, const std::string& path, const std::string& name) {
  for (size_t at; !path.empty() && (at = message.find(path)) != std::string::npos;)
    message.replace(at, path.size(), name);
  const std::string folder = path.substr(0, path.rfind('/') + 1);
  for (size_t at; !folder.empty() && (at = message.find(folder)) != std::string::npos;)
    message.erase(at, folder.size());
  return message;
}

}  // namespace tessera
