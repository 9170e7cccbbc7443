#pragma once
// A GET to the server a worker serves, with its bearer token: the asset
// cache's downloads and checks, and the question which queue to join.
#include <httplib.h>

#include <string>

namespace tessera {

// A server URL as --server takes it: http://HOST[:PORT][/], HOST a name, an
// IPv4 address or a bracketed IPv6 address ([::1]).
struct ServerAddress {
  std::string host;  // without brackets
  int port = 80;
  std::string url;  // http://HOST:PORT, the form httplib's client takes (no path, not even "/")
};
// Throws std::invalid_argument saying what is wrong with `url`.
ServerAddress parseServerUrl(const std::string& url);

httplib::Result serverGet(const std::string& serverUrl, const std::string& token, const std::string& path,
                          int connectSeconds, int readSeconds);
// ConfigurationError if the answer says the server refuses the token: a
// worker that went on would fail every job it touched.
void requireTokenAccepted(const std::string& serverUrl, const httplib::Result& res);

}  // namespace tessera
