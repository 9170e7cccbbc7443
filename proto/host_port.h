#pragma once
// The HOST[:PORT] of a URL, as the Redis URLs and the worker's --server URL
// both write it: HOST a name, an IPv4 address or an IPv6 address in brackets,
// which keep its colons apart from the port's.
#include <optional>
#include <string>

namespace tessera {

struct HostPort {
  std::string host;                 // without brackets; may be empty
  std::optional<std::string> port;  // the text after the port's colon, unchecked
};
// Without brackets the port is what follows the last colon. nullopt if a
// bracket is not closed, is followed by anything but ":PORT", or stands
// inside a host (which joinHostPort could not write back).
std::optional<HostPort> splitHostPort(const std::string& authority);
// 1-65535, or nullopt.
std::optional<int> parsePort(const std::string& text);
// HOST:PORT, an IPv6 host in brackets: what splitHostPort reads back.
std::string joinHostPort(const std::string& host, int port);

}  // namespace tessera
