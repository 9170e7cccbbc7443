#pragma once
// CSRF and DNS-rebinding defences (README "Security"). A page of another
// site can make a browser send requests to a loopback server: a state-changing
// request whose Origin is not the server's own is refused, and a Host header
// that names some other site (what a rebinding page sends) too. IP literals
// pass: a rebinding attack needs a name the attacker's DNS answers for.
#include <string>
#include <vector>

namespace tessera {

// `host`: a Host header ("name", "name:port", "[v6]:port").
bool hostAllowed(const std::string& host, const std::vector<std::string>& publicHosts);
// `origin`: an Origin header ("http://name:port"); true if it names `host`.
bool sameOrigin(const std::string& origin, const std::string& host);

}  // namespace tessera
