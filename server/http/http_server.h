#pragma once
// The event-driven HTTP/1.1 server on Boost.Beast and Asio (README "Service":
// why Beast). One thread runs the event loop (accepting, parsing, writing,
// timers); handlers run on two small pools, so a slow validation or a lock
// never stalls the loop; event streams are written by the loop too. Every
// limit of HttpLimits is enforced here.
#include <atomic>
#include <memory>
#include <string>

#include "gate.h"
#include "limits.h"
#include "router.h"
#include "sse.h"

namespace tessera {

struct ServerState;  // connection.h

class HttpServer {
 public:
  HttpServer(const Router& router, const Gate& gate, EventStreams& streams, const HttpLimits& limits);
  ~HttpServer();
  // false (with `error`) if it cannot listen there.
  bool bind(const std::string& host, int port, std::string& error);
  // Serves until SIGINT or SIGTERM (or stop()).
  void run();
  void stop();
  // Prometheus text: open connections and streams, clients dropped by reason.
  std::string metricsText() const;

 private:
  std::unique_ptr<ServerState> state_;
};

}  // namespace tessera
