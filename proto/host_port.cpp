#include "host_port.h"

#include <cstdlib>

namespace tessera {

std::optional<HostPort> splitHostPort(const std::string& authority) {
  HostPort hp;
  if (!authority.empty() && authority[0] == '[') {
    const size_t close = authority.find(']');
    if (close == std::string::npos || close == 1) return std::nullopt;
    hp.host = authority.substr(1, close - 1);
    if (hp.host.find('[') != std::string::npos) return std::nullopt;
    if (close + 1 < authority.size()) {
      if (authority[close + 1] != ':') return std::nullopt;
      hp.port = authority.substr(close + 2);
    }
    return hp;
  }
  const size_t colon = authority.rfind(':');
  hp.host = authority.substr(0, colon);
  // A bracket no name has: joinHostPort would write something this reads otherwise.
  if (hp.host.find_first_of("[]") != std::string::npos) return std::nullopt;
  if (colon != std::string::npos) hp.port = authority.substr(colon + 1);
  return hp;
}

std::optional<int> parsePort(const std::string& text) {
  // Digits only: strtol alone would take " 80" and "+80".
  if (text.empty() || text.size() > 5 || text.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  const long port = std::strtol(text.c_str(), nullptr, 10);
  if (port <= 0 || port > 65535) return std::nullopt;
  return int(port);
}

std::string joinHostPort(const std::string& host, int port) {
  const bool ipv6 = host.find(':') != std::string::npos;
  return (ipv6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

}  // namespace tessera
