#include "server_get.h"

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <stdexcept>

#include "render/errors.h"

namespace tessera {

ServerAddress parseServerUrl(const std::string& url) {
  const std::string scheme = "http://";
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("expected http://HOST:PORT, got '" + url + "' (" + why + ")");
  };
  if (url.rfind(scheme, 0) != 0) throw bad(url.rfind("https://", 0) == 0 ? "TLS is not spoken here" : "no http://");
  std::string rest = url.substr(scheme.size());
  if (!rest.empty() && rest.back() == '/') rest.pop_back();
  if (rest.find_first_of("/?#") != std::string::npos) throw bad("a path: the worker finds the API itself");
  if (rest.find('@') != std::string::npos) throw bad("user info: give the token with --token-file");
  ServerAddress a;
  std::optional<std::string> port;
  if (!rest.empty() && rest[0] == '[') {
    const size_t close = rest.find(']');
    if (close == std::string::npos || close == 1 || (close + 1 < rest.size() && rest[close + 1] != ':'))
      throw bad("an IPv6 address goes in brackets: http://[ADDRESS]:PORT");
    a.host = rest.substr(1, close - 1);
    if (close + 1 < rest.size()) port = rest.substr(close + 2);
  } else {
    if (std::count(rest.begin(), rest.end(), ':') > 1) throw bad("an IPv6 address goes in brackets: http://[ADDRESS]:PORT");
    const size_t colon = rest.find(':');
    a.host = rest.substr(0, colon);
    if (colon != std::string::npos) port = rest.substr(colon + 1);
  }
  if (a.host.empty()) throw bad("no host");
  if (port) {
    char* end = nullptr;
    const long p = std::strtol(port->c_str(), &end, 10);
    if (port->empty() || *end != '\0' || p <= 0 || p > 65535) throw bad("the port must be 1-65535");
    a.port = int(p);
  }
  const bool ipv6 = a.host.find(':') != std::string::npos;
  a.url = scheme + (ipv6 ? "[" + a.host + "]" : a.host) + ":" + std::to_string(a.port);
  return a;
}

httplib::Result serverGet(const std::string& serverUrl, const std::string& token, const std::string& path,
                          int connectSeconds, int readSeconds) {
  httplib::Client client(serverUrl);
  client.set_connection_timeout(connectSeconds);
  client.set_read_timeout(readSeconds);
  httplib::Headers headers;
  if (!token.empty()) headers.emplace("Authorization", "Bearer " + token);
  return client.Get(path.c_str(), headers);
}

void requireTokenAccepted(const std::string& serverUrl, const httplib::Result& res) {
  if (res && (res->status == 401 || res->status == 403))
    throw ConfigurationError("the server at " + serverUrl + " refuses this worker's token (HTTP " +
                             std::to_string(res->status) + "): check --token-file");
}

}  // namespace tessera
