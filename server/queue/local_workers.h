#pragma once
// In farm mode, `--workers N` still starts N workers on the server's machine:
// ordinary farm workers (`tessera-worker --server URL --queue redis://...`)
// that this supervisor restarts when they exit.
#include <sys/types.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

namespace tessera {

class LocalWorkers {
 public:
  LocalWorkers(std::vector<std::string> argv, int count);
  ~LocalWorkers();
  void start();
  void stop();

 private:
  pid_t spawn() const;
  std::vector<std::string> argv_;
  int count_;
  std::vector<pid_t> pids_;
  std::atomic<bool> stopping_{false};
  std::thread supervisor_;
};

}  // namespace tessera
