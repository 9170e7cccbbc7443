#include "local_workers.h"
#include "log.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace tessera {

LocalWorkers::LocalWorkers(std::vector<std::string> argv, int count) : argv_(std::move(argv)), count_(count) {}

LocalWorkers::~LocalWorkers() { stop(); }

pid_t LocalWorkers::spawn() const {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    std::vector<char*> argv;
    for (const std::string& a : argv_) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

void LocalWorkers::start() {
  for (int i = 0; i < count_; ++i) pids_.push_back(spawn());
  supervisor_ = std::thread([this] {
    while (!stopping_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
      for (pid_t& pid : pids_) {
        int status = 0;
        if (pid > 0 && ::waitpid(pid, &status, WNOHANG) == pid && !stopping_) {
          logging::warn("local farm worker exited; restarting it", {{"pid", std::to_string(int(pid))}});
          pid = spawn();
        }
      }
    }
  });
}

void LocalWorkers::stop() {
  if (stopping_.exchange(true)) return;
  if (supervisor_.joinable()) supervisor_.join();
  for (pid_t pid : pids_)
    if (pid > 0) ::kill(pid, SIGTERM);
  for (pid_t pid : pids_)
    if (pid > 0) ::waitpid(pid, nullptr, 0);
}

}  // namespace tessera
