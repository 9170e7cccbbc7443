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
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    text.erase(0, text.find_first_not_of("\r\n") == std::string::npos ? text.size() : text.find_first_not_of("\r\n"));
    for (size_t at; (at = text.find_first_of("\r\n")) != std::string::npos;) {
      const size_t end = text.find_first_not_of("\r\n", at);
      text.replace(at, end == std::string::npos ? std::string::npos : end - at, "; ");
    }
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

}  // namespace tessera
