#pragma once
// --keep-jobs-days: a thread that purges ended jobs (their files and their
// entry) once their end is older than that. 0 keeps them for ever.
#include <condition_variable>
#include <mutex>
#include <thread>

namespace tessera {

class Scheduler;

class Retention {
 public:
  Retention(Scheduler& scheduler, double keepDays);
  ~Retention();
  void start();
  void stop();

 private:
  void loop();
  Scheduler& scheduler_;
  double keepSeconds_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace tessera
