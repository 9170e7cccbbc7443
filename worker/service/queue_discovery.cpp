#include "queue_discovery.h"

#include <httplib.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include <nlohmann/json.hpp>

#include "render/errors.h"

namespace tessera {

std::string queueOfServer(const std::string& serverUrl, const std::string& token, double patienceSeconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(patienceSeconds);
  httplib::Headers headers;
  if (!token.empty()) headers.emplace("Authorization", "Bearer " + token);
  bool waited = false;
  for (;;) {
    httplib::Client client(serverUrl);
    client.set_connection_timeout(5);
    client.set_read_timeout(10);
    const httplib::Result res = client.Get("/api/v1/workers", headers);
    if (res) {
      if (res->status == 401 || res->status == 403)
        throw ConfigurationError("the server at " + serverUrl + " refuses this worker's token (HTTP " +
                                 std::to_string(res->status) + "): check --token-file");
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
      return url;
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
