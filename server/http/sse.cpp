#include "sse.h"

namespace tessera {

EventStreams::EventStreams(Fetch fetch, int pollMs, int keepAliveMs)
    : fetch_(std::move(fetch)), poll_(std::max(1, pollMs)), keepAlive_(std::max(1, keepAliveMs)) {}

EventStreams::~EventStreams() { stop(); }

void EventStreams::start() { thread_ = std::thread([this] { loop(); }); }

void EventStreams::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void EventStreams::add(std::weak_ptr<StreamSink> sink, const std::string& jobId, size_t first) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    added_.push_back({std::move(sink), jobId, first, std::chrono::steady_clock::now()});
  }
  cv_.notify_all();  // a new stream gets its first events at once
}

void EventStreams::loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    for (Entry& e : added_) entries_.push_back(std::move(e));
    added_.clear();
    lock.unlock();
    const auto now = std::chrono::steady_clock::now();
    size_t kept = 0;
    for (size_t i = 0; i < entries_.size(); ++i) {
      Entry& e = entries_[i];
      std::shared_ptr<StreamSink> sink = e.sink.lock();
      if (!sink || sink->closed()) continue;
      std::string text;
      bool terminal = false;
      const bool exists = fetch_(e.jobId, e.next, text, terminal);
      if (!exists || terminal) {
        sink->push(std::move(text), true);
        continue;
      }
      if (!text.empty()) {
        sink->push(std::move(text), false);
        e.lastSent = now;
      } else if (now - e.lastSent >= keepAlive_) {
        sink->push(": keep-alive\n\n", false);
        e.lastSent = now;
      }
      if (kept != i) entries_[kept] = std::move(e);
      ++kept;
    }
    entries_.resize(kept);
    lock.lock();
    cv_.wait_for(lock, poll_, [this] { return stopping_ || !added_.empty(); });
  }
}

}  // namespace tessera
