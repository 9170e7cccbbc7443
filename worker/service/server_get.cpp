#include "server_get.h"

#include <algorithm>
#include <optional>
#include <stdexcept>

#include "host_port.h"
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
  if (rest.find('[') != 0 && std::count(rest.begin(), rest.end(), ':') > 1)
    throw bad("an IPv6 address goes in brackets: http://[ADDRESS]:PORT");
  const std::optional<HostPort> hp = splitHostPort(rest);
  if (!hp) throw bad("an IPv6 address goes in brackets: http://[ADDRESS]:PORT");
  ServerAddress a;
  a.host = hp->host;
  if (a.host.empty()) throw bad("no host");
  if (hp->port) {
    const std::optional<int> port = parsePort(*hp->port);
    if (!port) throw bad("the port must be 1-65535");
    a.port = *port;
  }
  a.url = scheme + joinHostPort(a.host, a.port);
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
