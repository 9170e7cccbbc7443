"""Server-Sent Events from GET /jobs/{id}/events: (event, data) pairs, with
a resume after a dropped connection (Last-Event-ID)."""
import json
import time

from .http import ApiError, quote

TERMINAL = ("done", "failed", "canceled")


def read_stream(response):
    """Yields (event, data, id) from an open text/event-stream response."""
    name, data, event_id = None, [], None
    for raw in response:
        line = raw.decode("utf-8").rstrip("\r\n")
        if line == "":
            if name is not None or data:
                payload = json.loads("\n".join(data)) if data else None
                yield name or "message", payload, event_id
            name, data = None, []
        elif line.startswith(":"):
            continue
        elif line.startswith("event:"):
            name = line[6:].strip()
        elif line.startswith("id:"):
            event_id = line[3:].strip()
        elif line.startswith("data:"):
            data.append(line[5:].lstrip(" "))


def job_events(client, job_id, retries=5):
    """Yields (event, data) until the job's end event; reconnects after the
    last event seen when the connection drops. Ends without an end event only
    if the server answers 204 (the end was already seen)."""
    last_id, failures = None, 0
    while True:
        headers = {"Last-Event-ID": last_id} if last_id else {}
        try:
            with client.open("GET", "/jobs/%s/events" % quote(job_id), headers=headers, timeout=30) as r:
                if r.status == 204:
                    return
                for event, data, event_id in read_stream(r):
                    last_id = event_id or last_id
                    failures = 0
                    yield event, data
                    if event in TERMINAL:
                        return
        except ApiError as e:
            if e.status is not None and e.status != 503:
                raise
            failures += 1
            if failures > retries:
                raise
        except OSError:  # the connection dropped (or timed out between events)
            failures += 1
            if failures > retries:
                raise ApiError(None, "stream", "the event stream of %s keeps dropping" % job_id) from None
        time.sleep(min(5.0, 0.5 * failures))
