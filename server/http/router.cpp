#include "router.h"

namespace tessera {

void Router::add(const std::string& method, const std::string& pattern, RouteOptions options, Handler handler) {
  routes_.push_back({method, std::regex(pattern), std::move(handler), options});
}

Router::Match Router::match(const std::string& method, const std::string& path) const {
  const std::string wanted = method == "HEAD" ? "GET" : method;
  Match m;
  for (const char* name : {"GET", "POST", "DELETE"}) {
    for (const Route& r : routes_) {
      if (r.method != name) continue;
      std::smatch groups;
      if (!std::regex_match(path, groups, r.pattern)) continue;
      m.allowed += (m.allowed.empty() ? "" : ", ") + std::string(name);
      if (!m.route && r.method == wanted) {
        m.route = &r;
        for (size_t i = 1; i < groups.size(); ++i) m.groups.push_back(groups[i].str());
      }
      break;  // the first route of this method that matches is the one
    }
  }
  return m;
}

}  // namespace tessera
