#include "validator.h"
#include "log.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <thread>

#include "files.h"
#include "render/errors.h"  // the validator's exit statuses (those of the worker)
#include "service_error.h"

namespace tessera {

namespace {

std::string readAll(int fd) {
  std::string bytes;
  char buf[8192];
  ::lseek(fd, 0, SEEK_SET);
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) bytes.append(buf, size_t(n));
  return bytes;
}

// The validator's own error line ("tessera-validate: FILE: problem"), without
// its prefix; libraries (libpng) may have written lines of their own around it.
std::string validatorErrorLine(const std::string& stderrText) {
  const std::string prefix = "tessera-validate: ";
  std::string last;
  size_t start = 0;
  while (start < stderrText.size()) {
    size_t end = stderrText.find('\n', start);
    if (end == std::string::npos) end = stderrText.size();
    std::string line = stderrText.substr(start, end - start);
    while (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.rfind(prefix, 0) == 0) return line.substr(prefix.size());
    if (!line.empty()) last = line;
    start = end + 1;
  }
  return last;
}

}  // namespace

size_t validationMemoryLimit(const ValidatorOptions& options, size_t bytes, uint64_t pixels) {
  const long double want = (long double)(size_t(1) << 30) + 16.0L * bytes + 40.0L * pixels;
  return want >= (long double)options.memoryLimitBytes ? options.memoryLimitBytes : size_t(want);
}

nlohmann::json validateAsset(const ValidatorOptions& options, const std::string& kind, const std::string& path,
                             const std::string& displayName) {
  // The validator's output goes to anonymous files (tmpfile: already
  // unlinked), not beside the upload, where a name could collide with one of
  // the user's files.
  std::unique_ptr<FILE, int (*)(FILE*)> outFile(std::tmpfile(), &std::fclose), errFile(std::tmpfile(), &std::fclose);
  if (!outFile || !errFile) throw std::runtime_error("cannot make the validator's output files");
  const int out = ::fileno(outFile.get()), err = ::fileno(errFile.get());
  // Not inherited by the server's other children (local workers it restarts meanwhile).
  ::fcntl(out, F_SETFD, FD_CLOEXEC);
  ::fcntl(err, F_SETFD, FD_CLOEXEC);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("cannot start the validator");
  if (pid == 0) {
    const int in = ::open("/dev/null", O_RDONLY);
    if (in < 0) ::_exit(126);
    ::dup2(in, STDIN_FILENO);
    ::dup2(out, STDOUT_FILENO);
    ::dup2(err, STDERR_FILENO);
    struct rlimit limit;
    limit.rlim_cur = limit.rlim_max = rlim_t(options.memoryLimitBytes);
    ::setrlimit(RLIMIT_AS, &limit);
    const char* argv[] = {options.validatorBinary.c_str(), kind.c_str(), path.c_str(), nullptr};
    ::execv(argv[0], const_cast<char* const*>(argv));
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(options.timeoutSeconds);
  int status = 0;
  bool timedOut = false;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      timedOut = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const std::string output = readAll(out);
  std::string message = readAll(err);
  if (timedOut) throw unprocessable(displayName + ": validation took longer than the limit; the file is rejected");
  if (WIFSIGNALED(status))
    throw unprocessable(displayName + ": the file crashed the parser (signal " + std::to_string(WTERMSIG(status)) +
                        "); it is rejected");
  // 127: the validator did not start (execv failed, or the dynamic loader
  // lacks one of its libraries); it never exits so itself.
  if (WIFEXITED(status) && (WEXITSTATUS(status) == kExitInstallationError || WEXITSTATUS(status) == 127)) {
    // Not the upload's fault: the server's own install is incomplete. The log
    // gets the details (paths), the client a 500 that says so.
    logging::error("validating " + displayName + ": " +
                   (WEXITSTATUS(status) == 127 ? options.validatorBinary + " did not start (exit 127): " : "") + message);
    throw ServiceError(500, "internal", "the server cannot validate " + displayName +
                                            ": its installation is incomplete (see the server's log)");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    message = validatorErrorLine(message);
    // The validator names its temporary path; the client knows the file by its own name.
    message = renamingLocalPath(message, path, displayName);
    if (message.empty()) message = displayName + ": rejected (exit " + std::to_string(WEXITSTATUS(status)) + ")";
    throw unprocessable(message);
  }
  try {
    return nlohmann::json::parse(output);
  } catch (const std::exception&) {
    throw std::runtime_error("the validator printed no result for " + displayName);
  }
}

}  // namespace tessera
