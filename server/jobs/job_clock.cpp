#include "job_clock.h"

#include <chrono>

#include "scheduler.h"

namespace tessera {

JobClock::~JobClock() { stop(); }

void JobClock::start() { thread_ = std::thread([this] { loop(); }); }

void JobClock::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void JobClock::loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    lock.unlock();
    scheduler_.enforceTimeLimits();
    lock.lock();
    cv_.wait_for(lock, std::chrono::milliseconds(100), [this] { return stopping_; });
  }
}

}  // namespace tessera
