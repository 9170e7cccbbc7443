#pragma once
// Server-Sent Event streams without a thread each: one thread looks for new
// events of every open stream every eventPollMs and hands them to the
// stream's connection, which writes them asynchronously. A watcher costs a
// socket and its unsent bytes (bounded by HttpLimits::streamBufferBytes).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace tessera {

// The connection side of a stream (connection.h).
class StreamSink {
 public:
  virtual ~StreamSink() = default;
  // Called from the stream thread; `last`: nothing follows, close after it.
  virtual void push(std::string text, bool last) = 0;
  virtual bool closed() const = 0;
};

class EventStreams {
 public:
  // Appends the events of job `id` from index `next` on to `text` (formatted
  // as SSE) and advances `next`; `terminal` once the last one is in. false:
  // the job is gone.
  using Fetch = std::function<bool(const std::string& id, size_t& next, std::string& text, bool& terminal)>;

  EventStreams(Fetch fetch, int pollMs, int keepAliveMs);
  ~EventStreams();
  void start();
  void stop();
  void add(std::weak_ptr<StreamSink> sink, const std::string& jobId, size_t first);

 private:
  struct Entry {
    std::weak_ptr<StreamSink> sink;
    std::string jobId;
    size_t next = 0;
    std::chrono::steady_clock::time_point lastSent;
  };
  void loop();

  Fetch fetch_;
  std::chrono::milliseconds poll_, keepAlive_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Entry> entries_, added_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace tessera
