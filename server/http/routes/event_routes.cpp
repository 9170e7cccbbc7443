// A job's events as a server-sent event stream (GET .../events): the route
// starts the stream, eventFetcher feeds it.
#include "routes.h"

#include <chrono>
#include <vector>

#include "http/json_views.h"
#include "jobs/scheduler.h"
#include "route_kit.h"

namespace tessera {

namespace {

// Tells this server's event ids from those of an earlier run of it.
const std::string& serverEpoch() {
  static const std::string epoch = std::to_string(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  return epoch;
}

std::string eventId(size_t index) { return serverEpoch() + "-" + std::to_string(index); }

// The index of the first event to send for a Last-Event-ID header: after the
// one named, if this server named it, else from the start.
size_t resumeAfter(const std::string& lastEventId) {
  const std::string prefix = serverEpoch() + "-";
  if (lastEventId.size() <= prefix.size() || lastEventId.compare(0, prefix.size(), prefix) != 0) return 0;
  const std::string index = lastEventId.substr(prefix.size());
  if (index.size() > 18 || index.find_first_not_of("0123456789") != std::string::npos) return 0;
  return size_t(std::stoull(index)) + 1;
}

}  // namespace

void installEventRoutes(Router& router, const RouteKinds& kinds, Scheduler& scheduler) {
  router.add("GET", R"(/api/v1/jobs/([^/]+)/events)", kinds.view, guarded([&scheduler](const Request& req, Response& res) {
    const std::string id = req.matches[0];
    if (!scheduler.status(id)) throw notFound("job '" + id + "' does not exist");
    // Event ids are "<this server's start>-<index>": a browser that lost the
    // connection sends the last one back as Last-Event-ID and resumes after
    // it; an id from before a restart (whose server numbered another list)
    // starts over.
    const size_t first = resumeAfter(req.header("last-event-id"));
    std::vector<JobEvent> pending;
    bool terminal = false;
    if (first > 0 && scheduler.events(id, first, pending, terminal, std::chrono::milliseconds(0)) && terminal &&
        pending.empty()) {
      res.status = 204;  // after an ended job's last event: nothing will come, and an EventSource stops
      return;
    }
    res.setHeader("Cache-Control", "no-store");
    res.stream = EventStreamStart{id, first};
  }));
}

EventStreams::Fetch eventFetcher(Scheduler& scheduler) {
  return [&scheduler](const std::string& id, size_t& next, std::string& text, bool& terminal) {
    std::vector<JobEvent> events;
    if (!scheduler.events(id, next, events, terminal, std::chrono::milliseconds(0))) return false;
    for (const JobEvent& e : events)
      text += "id: " + eventId(next++) + "\nevent: " + e.type + "\ndata: " + toJson(e).dump() + "\n\n";
    return true;
  };
}

}  // namespace tessera
