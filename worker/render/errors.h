#pragma once
// Bad user input (a file, a flag, a probe) is an InputError: the CLI prints it
// as one line naming the file and exits 2; the server answers it with a 4xx.
#include <stdexcept>
#include <string>

namespace tessera {

class InputError : public std::runtime_error {
 public:
  InputError(const std::string& source, const std::string& problem)
      : std::runtime_error(source.empty() ? problem : source + ": " + problem),
        source_(source), problem_(problem) {}
  const std::string& source() const { return source_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string source_, problem_;
};

}  // namespace tessera
