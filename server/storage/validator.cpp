#include "validator.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include "files.h"
#include "render/errors.h"  // the worker's exit statuses
#include "service_error.h"

namespace tessera {

nlohmann::json validateAsset(const ValidatorOptions& options, const std::string& kind, const std::string& path,
                             const std::string& displayName) {
  const std::string outPath = path + ".validate.out", errPath = path + ".validate.err";
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("cannot start the validator");
  if (pid == 0) {
    const int out = ::open(outPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int err = ::open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int in = ::open("/dev/null", O_RDONLY);
    if (out < 0 || err < 0 || in < 0) ::_exit(126);
    ::dup2(in, STDIN_FILENO);
    ::dup2(out, STDOUT_FILENO);
    ::dup2(err, STDERR_FILENO);
    struct rlimit limit;
    limit.rlim_cur = limit.rlim_max = rlim_t(options.memoryLimitBytes);
    ::setrlimit(RLIMIT_AS, &limit);
    const char* argv[] = {options.workerBinary.c_str(), "validate", kind.c_str(), path.c_str(), nullptr};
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
  std::string out, err;
  readFile(outPath, out);
  readFile(errPath, err);
  ::unlink(outPath.c_str());
  ::unlink(errPath.c_str());
  if (timedOut) throw unprocessable(displayName + ": validation took longer than the limit; the file is rejected");
  if (WIFSIGNALED(status))
    throw unprocessable(displayName + ": the file crashed the parser (signal " + std::to_string(WTERMSIG(status)) +
                        "); it is rejected");
  if (WIFEXITED(status) && WEXITSTATUS(status) == kExitInstallationError) {
    // Not the upload's fault: the server's own install is incomplete. The log
    // gets the details (paths), the client a 500 that says so.
    std::fprintf(stderr, "tessera-server: validating %s: %s", displayName.c_str(), err.c_str());
    throw ServiceError(500, "internal", "the server cannot validate " + displayName +
                                            ": its installation is incomplete (see the server's log)");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
    const std::string prefix = "tessera-worker: ";
    if (err.rfind(prefix, 0) == 0) err = err.substr(prefix.size());
    // The validator names its temporary path; the client knows the file by its own name.
    for (size_t at; (at = err.find(path)) != std::string::npos;) err.replace(at, path.size(), displayName);
    // Nor does the client need the server's folders: paths are shown relative to the upload.
    const std::string folder = path.substr(0, path.rfind('/') + 1);
    for (size_t at; !folder.empty() && (at = err.find(folder)) != std::string::npos;) err.erase(at, folder.size());
    if (err.empty()) err = displayName + ": rejected (exit " + std::to_string(WEXITSTATUS(status)) + ")";
    throw unprocessable(err);
  }
  try {
    return nlohmann::json::parse(out);
  } catch (const std::exception&) {
    throw std::runtime_error("the validator printed no result for " + displayName);
  }
}

}  // namespace tessera
