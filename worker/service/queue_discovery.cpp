#include "queue_discovery.h"
#include "log.h"

#include <chrono>
#include <cstdio>
#include <thread>

#include <nlohmann/json.hpp>

#include "redis_wire.h"
#include "render/errors.h"
#include "server_get.h"

namespace tessera {

namespace {

bool isLoopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host == "::" || host == "0.0.0.0" || host.rfind("127.", 0) == 0;
}

}  // namespace

// The server names Redis as it reaches it. A loopback address there means
// Redis runs on the server's host, which this worker reaches by the name it
// was given for the server.
std::string queueUrlSeenFrom(const std::string& queueUrl, const std::string& serverHost) {
  redis::Address redis;
  try {
    redis = redis::parseUrl(queueUrl);
  } catch (const std::invalid_argument&) {
    return queueUrl;  // the caller's own check of the URL says what is wrong with it
  }
  if (!isLoopback(redis.host) || isLoopback(serverHost)) return queueUrl;
  redis.host = serverHost;
  return redis::formatUrl(redis);
}

std::string queueOfServer(const ServerAddress& server, const std::string& token, double patienceSeconds) {
  const std::string& serverUrl = server.url;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(patienceSeconds);
  bool waited = false;
  for (;;) {
    const httplib::Result res = serverGet(serverUrl, token, "/api/v1/workers", 5, 10);
    if (res) {
      requireTokenAccepted(serverUrl, res);
      nlohmann::json answer;
      try {
        answer = nlohmann::json::parse(res->body);
      } catch (const nlohmann::json::exception&) {
      }
      const std::string queue = answer.is_object() ? answer.value("queue", "") : "";
      if (res->status != 200 || queue.empty())
        throw ConfigurationError("the server at " + serverUrl + " does not say which queue it runs (GET /api/v1/workers: HTTP " +
                                 std::to_string(res->status) + "): give --queue redis://HOST:PORT");
      if (queue == "embedded")
        throw ConfigurationError("the server at " + serverUrl +
                                 " runs the embedded queue, whose workers it starts itself (tessera-server --workers N); "
                                 "for workers on other hosts, start it with --queue redis://HOST:PORT");
      const std::string url = answer.value("queue_url", "");
      if (url.empty())
        throw ConfigurationError("the server at " + serverUrl + " runs a '" + queue +
                                 "' queue but does not say where: give --queue redis://HOST:PORT");
      const std::string seen = queueUrlSeenFrom(url, server.host);
      if (seen != url)
        logging::info("the server names its queue " + url + ", on its own host: using " + seen);
      return seen;
    }
    if (std::chrono::steady_clock::now() >= deadline)
      throw ConfigurationError("the server at " + serverUrl +
                               " does not answer, so this worker cannot learn its queue: start the server, or give "
                               "--queue redis://HOST:PORT");
    if (!waited) logging::info("waiting for the server at " + serverUrl + " to say which queue it runs");
    waited = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
}

}  // namespace tessera
