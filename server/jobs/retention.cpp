#include "retention.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "log.h"
#include "scheduler.h"

namespace tessera {

Retention::Retention(Scheduler& scheduler, double keepDays) : scheduler_(scheduler), keepSeconds_(keepDays * 86400.0) {}

Retention::~Retention() { stop(); }

void Retention::start() {
  if (keepSeconds_ > 0) thread_ = std::thread([this] { loop(); });
}

void Retention::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Retention::loop() {
  // A tenth of the retention between sweeps, between 0.1 s and an hour.
  const auto period = std::chrono::milliseconds(long(std::clamp(keepSeconds_ / 10.0, 0.1, 3600.0) * 1000));
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    lock.unlock();
    const auto cutoff = std::filesystem::file_time_type::clock::now() -
                        std::chrono::duration_cast<std::filesystem::file_time_type::duration>(
                            std::chrono::duration<double>(keepSeconds_));
    for (const std::string& id : scheduler_.endedBefore(cutoff)) {
      try {
        if (scheduler_.purge(id) == Scheduler::PurgeResult::Purged)
          logging::info("it ended more than --keep-jobs-days ago: removed", {{"job", id}});
      } catch (const std::exception& e) {
        logging::error(std::string("removing the job: ") + e.what(), {{"job", id}});
      }
    }
    lock.lock();
    cv_.wait_for(lock, period, [this] { return stopping_; });
  }
}

}  // namespace tessera
