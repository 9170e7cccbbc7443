#include "queue_discovery.h"

#include <chrono>
#include <cstdio>
#include <thread>

#include <nlohmann/json.hpp>

#include "render/errors.h"
#include "server_get.h"

namespace tessera {

namespace {

bool isLoopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host == "0.0.0.0" || host.rfind("127.", 0) == 0;
}

// "scheme://HOST:PORT/..." -> HOST (no IPv6 brackets: neither URL form takes them).
std::string hostOf(const std::string& url) {
  const size_t start = url.find("://");
  if (start == std::string::npos) return "";
  const size_t from = start + 3, end = url.find_first_of(":/", from);
  return url.substr(from, end == std::string::npos ? std::string::npos : end - from);
}

// The server names Redis as it reaches it. A loopback address there means
// Redis runs on the server's host, which this worker reaches by the name it
// was given for the server.
std::string asSeenFromHere(const std::string& queueUrl, const std::string& serverUrl) {
  const std::string redisHost = hostOf(queueUrl), serverHost = hostOf(serverUrl);
  if (redisHost.empty() || serverHost.empty() || !isLoopback(redisHost) || isLoopback(serverHost)) return queueUrl;
  const size_t at = queueUrl.find(redisHost);
  std::string url = queueUrl;
  url.replace(at, redisHost.size(), serverHost);
  std::fprintf(stderr, "tessera-worker: the server names its queue %s, on its own host: using %s\n", queueUrl.c_str(),
               url.c_str());
  return url;
}

}  // namespace

std::string queueOfServer(const std::string& serverUrl, const std::string& token, double patienceSeconds) {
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
      return asSeenFromHere(url, serverUrl);
    }
    if (std::chrono::steady_clock::now() >= deadline)
      throw ConfigurationError("the server at " + serverUrl +
                               " does not answer, so this worker cannot learn its queue: start the server, or give "
                               "--queue redis://HOST:PORT");
    if (!waited) std::fprintf(stderr, "tessera-worker: waiting for the server at %s to say which queue it runs\n", serverUrl.c_str());
    waited = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
}

}  // namespace tessera
