#pragma once
// The HTTP layer's explicit limits (README "Service": every one has a flag).
// A request past one is answered with a JSON error and its connection closed;
// a client too slow for a deadline is dropped.
#include <cstddef>
#include <string>
#include <vector>

namespace tessera {

struct HttpLimits {
  size_t maxHeaderBytes = 16 << 10;     // the request line and every header line together (431 past it)
  size_t maxHeaderCount = 100;          // header lines (431 past it)
  int idleTimeoutMs = 30000;            // to a request's first byte (a new or a kept-alive connection)
  int headerTimeoutMs = 10000;          // from the first byte to the end of the headers
  int bodyTimeoutMs = 60000;            // to the end of the body, plus 1 s per MiB of it
  int sendTimeoutMs = 60000;            // to send a response, plus 1 s per MiB of it
  int maxConnections = 4096;            // open connections, all clients together
  int maxConnectionsPerClient = 256;    // open connections of one client address
  int maxEventStreams = 2048;           // open event streams, all clients together
  int maxEventStreamsPerClient = 32;    // open event streams of one client address
  size_t streamBufferBytes = 256 << 10; // an event stream's bytes the client has not taken yet
  int eventKeepAliveMs = 1000;          // a comment line on an idle event stream
  int eventPollMs = 100;                // how often event streams look for new events
  int handlerThreads = 4;               // the pool that runs handlers (they may block)
  int uploadThreads = 2;                // the pool that runs uploads (validation takes seconds)
  int maxWaitingUploads = 8;            // uploads held waiting for one of those threads (503 past it)
};

}  // namespace tessera
