#pragma once
// time_limit_s as a deadline: a thread that asks the scheduler a few times a
// second to end the jobs past their limit, so that a job ends on time even
// while no result comes (a long pass, dead workers).
#include <condition_variable>
#include <mutex>
#include <thread>

namespace tessera {

class Scheduler;

class JobClock {
 public:
  explicit JobClock(Scheduler& scheduler) : scheduler_(scheduler) {}
  ~JobClock();
  void start();
  void stop();

 private:
  void loop();
  Scheduler& scheduler_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace tessera
