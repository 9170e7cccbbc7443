"""CONTRACT "REST API": GET /jobs/{id}/events, Server-Sent Events."""
import os
import threading

import tessera_e2e as t


def check_pass_events(events, passes, spp, job):
    kinds = [e for e, _ in events]
    assert kinds[-1] == "done", kinds
    assert kinds.count("done") == 1
    # progress, preview per pass, in pass order, then done.
    assert kinds[:-1] == ["progress", "preview"] * passes, kinds
    progress = [d for e, d in events if e == "progress"]
    preview = [d for e, d in events if e == "preview"]
    assert [p["pass"] for p in progress] == list(range(1, passes + 1)), "pass numbers must increase by one"
    assert [p["pass"] for p in preview] == list(range(1, passes + 1))
    spps = [p["samples_per_pixel"] for p in progress]
    assert spps == sorted(set(spps)) and spps[-1] == spp, spps
    assert [p["samples_per_pixel"] for p in preview] == spps
    for p in progress:
        assert p["job"] == job and p["passes"] == passes and p["spp"] == spp, p
        assert 0 < p["tiles_done"] <= p["tiles_total"], p
    tiles = [p["tiles_done"] for p in progress]
    assert tiles == sorted(tiles) and tiles[-1] == progress[-1]["tiles_total"]
    done = events[-1][1]
    assert done["job"] == job and done["state"] == "done" and done["samples_per_pixel"] == spp, done
    return preview


def test_events_in_order_end_with_done(client):
    spec = dict(scene=client.scene_id(), **t.SMALL)
    job = client.submit(spec)["id"]
    events = t.sse_events(client, job, timeout=60)
    preview = check_pass_events(events, passes=5, spp=16, job=job)
    assert client.job(job)["state"] == "done"
    # A preview event names a PNG that can be fetched.
    png = client.get(preview[-1]["png"])
    assert png.status == 200 and t.png_size(png.body) == (32, 24)
    # Read after the end, the stream replays the same events and closes.
    assert t.sse_events(client, job, timeout=30) == events


def test_two_listeners_on_a_running_job_see_the_same_stream(client):
    job = client.submit(dict(scene=client.scene_id(), **t.LONG))["id"]
    results = [None, None]

    def listen(i):
        results[i] = t.sse_events(client, job, timeout=120)

    threads = [threading.Thread(target=listen, args=(i,)) for i in range(2)]
    threads[0].start()
    client.wait_samples(job, 4)  # the second one joins mid-job
    threads[1].start()
    for th in threads:
        th.join(120)
    assert results[0] is not None and results[1] is not None
    check_pass_events(results[0], passes=8, spp=128, job=job)
    assert results[0] == results[1], "a late listener gets the events it missed, in the same order"


def test_failed_job_gets_a_failed_event(server, client):
    """A job whose scene a worker cannot load fails with a reason, and the
    stream ends with `failed` (the stored file is removed behind the server's back)."""
    scene = client.scene_id()
    os.remove(os.path.join(server.data_dir, "scenes", scene, "scene.glb"))
    job = client.submit(dict(scene=scene, **t.SMALL))["id"]
    events = t.sse_events(client, job, timeout=60)
    assert events[-1][0] == "failed", events
    st = client.job(job)
    assert st["state"] == "failed" and st["error"], st
    assert events[-1][1]["error"] == st["error"]
    assert client.healthy()
    # The worker survives, and other jobs still run.
    good = client.scene_id("cornell_glossy.glb")
    ok = client.submit(dict(scene=good, **t.SMALL))["id"]
    assert client.wait_job(ok)["state"] == "done"


def test_event_streams_past_the_limit_are_refused_and_the_api_stays_up(start_server):
    # Each open stream holds one of the server's 64 HTTP threads; at most 32
    # are let open, so that 70 listeners cannot starve the rest of the API.
    import http.client
    import time
    s = start_server(workers=0)  # the job stays queued: its stream never ends by itself
    c = s.client
    job = c.submit(dict(scene=c.scene_id(), **t.SMALL))["id"]
    host, port = s.url[len("http://"):].split(":")
    streams, refused = [], []
    try:
        for _ in range(40):
            conn = http.client.HTTPConnection(host, int(port), timeout=10)
            conn.request("GET", "/api/v1/jobs/%s/events" % job)
            r = conn.getresponse()
            if r.status == 200:
                streams.append((conn, r))
            else:
                refused.append((r.status, r.getheader("Retry-After"), r.read()))
                conn.close()
        assert len(streams) == 32, "%d streams open, %d refused" % (len(streams), len(refused))
        assert all(st == 503 and ra for st, ra, _ in refused), refused[:2]
        assert b"event streams" in refused[0][2], refused[0][2]
        t0 = time.time()
        assert c.healthy() and c.job(job)["state"] == "queued"
        assert time.time() - t0 < 5, "the API answered slowly with 32 streams open"
    finally:
        for conn, _ in streams:
            conn.close()
    # Closed streams give their places back (the server notices at its next keep-alive, within a second or two).
    deadline = time.time() + 15
    while True:
        conn = http.client.HTTPConnection(host, int(port), timeout=10)
        conn.request("GET", "/api/v1/jobs/%s/events" % job)
        status = conn.getresponse().status
        conn.close()
        if status == 200:
            break
        assert time.time() < deadline, "closed streams were not released"
        time.sleep(0.2)


def test_a_stream_resumes_after_the_last_event_id(start_server):
    """A browser's EventSource sends the id of the last event it saw when it
    reconnects: the stream goes on after that event, nothing twice (a page
    that appended every event again drew its chart back from the start). An
    id this server did not hand out (another run of it numbered another
    list) starts over."""
    s = start_server(workers=1)
    c = s.client
    job = c.submit(dict(scene=c.scene_id(), **t.SMALL))["id"]
    c.wait_job(job)
    full = t.sse_events(c, job, with_ids=True)
    assert len(full) >= 3 and full[-1][0] == "done", full
    ids = [i for _, _, i in full]
    assert None not in ids and len(set(ids)) == len(ids), ids
    for cut in (1, len(full) // 2, len(full) - 1):
        rest = t.sse_events(c, job, with_ids=True, headers={"Last-Event-ID": ids[cut - 1]})
        assert rest == full[cut:], "after %s: %s" % (ids[cut - 1], rest)
    # After an ended job's last event nothing more will come: 204, which
    # stops an EventSource from reconnecting for ever.
    r = c.get("/api/v1/jobs/%s/events" % job, headers={"Last-Event-ID": ids[-1]})
    assert r.status == 204, r
    epoch = ids[0].rsplit("-", 1)[0]
    for foreign in ("1-0", "0", "", epoch + "-", epoch + "-x", epoch + "-99999999999999999999999"):
        assert t.sse_events(c, job, with_ids=True, headers={"Last-Event-ID": foreign}) == full, foreign


def test_an_ended_jobs_last_event_is_the_same_after_a_restart(start_server):
    """Replayed after a restart, an ended job's last event carries the fields
    it had before (docs/openapi.yaml EndEvent): it was {job, error: ""} only."""
    first = start_server(workers=1)
    scene = first.client.scene_id()
    done = first.client.submit(dict(t.SMALL, scene=scene))["id"]
    canceled = first.client.submit(dict(t.LONG, scene=scene, spp=65536))["id"]
    first.client.wait_job(done)
    first.client.delete("/api/v1/jobs/" + canceled)
    before = {j: t.sse_events(first.client, j)[-1] for j in (done, canceled)}
    first.stop()
    again = start_server(workers=1, data_dir=first.data_dir)
    for job, (name, data) in before.items():
        after = t.sse_events(again.client, job)[-1]
        assert after[0] == name, (before, after)
        assert set(after[1]) == set(data) and after[1]["state"] == name, (data, after[1])
        assert after[1]["samples_per_pixel"] == data["samples_per_pixel"], (data, after[1])
        assert abs(after[1]["elapsed_s"] - data["elapsed_s"]) < 0.05, (data, after[1])
