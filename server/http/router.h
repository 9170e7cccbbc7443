#pragma once
// Routes: method + path pattern -> handler, with what each route allows
// (body size, the scope it needs, JSON only) and where it runs. A path that a
// route matches with another method is a 405 naming the methods it takes.
#include <functional>
#include <regex>
#include <string>
#include <vector>

#include "request.h"

namespace tessera {

using Handler = std::function<void(const Request&, Response&)>;

enum class RunOn {
  Loop,     // answered on the event loop (never blocks: /healthz)
  Handlers, // the handler pool (takes locks, reads files)
  Uploads,  // the upload pool (validation runs for seconds)
};

struct RouteOptions {
  size_t maxBodyBytes = 64 << 10;  // past it: 413 (bodies of routes that take none are ignored)
  Scope scope = Scope::None;      // None: open (the page, /healthz)
  bool jsonBody = false;          // Content-Type must be application/json
  RunOn runOn = RunOn::Handlers;
  std::string tooLargeMessage;    // the 413's message (default: the limit in bytes)
  // Non-empty: the body is written to a new file in this folder as it
  // arrives (Request::bodyFile), never held in memory. Uploads.
  std::string bodyFileDir;
};

struct Route {
  std::string method;
  std::regex pattern;
  Handler handler;
  RouteOptions options;
};

class Router {
 public:
  void add(const std::string& method, const std::string& pattern, RouteOptions options, Handler handler);

  struct Match {
    const Route* route = nullptr;    // null: no route of this method
    std::vector<std::string> groups;
    std::string allowed;             // the methods routes take for this path ("GET, DELETE"); "" for none
  };
  // HEAD is matched as GET.
  Match match(const std::string& method, const std::string& path) const;

 private:
  std::vector<Route> routes_;
};

}  // namespace tessera
