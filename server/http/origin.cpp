#include "origin.h"

#include <algorithm>
#include <cctype>

#include <boost/asio/ip/address.hpp>

namespace tessera {

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

// "name:port" -> "name"; "[::1]:80" -> "::1".
std::string hostName(const std::string& host) {
  if (!host.empty() && host[0] == '[') {
    const size_t end = host.find(']');
    return end == std::string::npos ? host : host.substr(1, end - 1);
  }
  const size_t colon = host.find(':');
  return colon == std::string::npos || host.find(':', colon + 1) != std::string::npos ? host : host.substr(0, colon);
}

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

bool hostAllowed(const std::string& host, const std::vector<std::string>& publicHosts) {
  std::string name = lower(hostName(host));
  if (!name.empty() && name.back() == '.') name.pop_back();
  if (name.empty()) return false;
  if (name == "localhost" || endsWith(name, ".localhost")) return true;  // RFC 6761: always loopback
  boost::system::error_code ec;
  boost::asio::ip::make_address(name, ec);
  if (!ec) return true;
  for (const std::string& h : publicHosts)
    if (lower(h) == name) return true;
  return false;
}

bool sameOrigin(const std::string& origin, const std::string& host) {
  const std::string o = lower(origin);
  std::string rest;
  if (o.compare(0, 7, "http://") == 0) rest = o.substr(7);
  else if (o.compare(0, 8, "https://") == 0) rest = o.substr(8);
  else return false;  // "null" (sandboxed frames, file:), or not an origin
  while (!rest.empty() && rest.back() == '/') rest.pop_back();
  std::string h = lower(host);
  if (rest == h) return true;
  // A default port may be left out of one and written in the other.
  for (const char* port : {":80", ":443"}) {
    if (rest + port == h || h + port == rest) return true;
  }
  return false;
}

}  // namespace tessera
