#include "server_get.h"

#include "render/errors.h"

namespace tessera {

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
