"""CONTRACT "REST API": jobs (submit, status, list, cancel, images), their
validation errors, unknown ids, /workers, /healthz, /metrics and the page."""
import json
import os
import re
import threading
import time

import numpy as np
import pytest

import tessera_e2e as t
from tessera_e2e import assert_error


def test_healthz_page_and_unknown_routes(client):
    r = client.get("/healthz")
    assert r.status == 200 and r.body == b"ok\n"
    page = client.get("/")
    assert page.status == 200 and page.header("Content-Type").startswith("text/html")
    assert b"<html" in page.body.lower()
    assert_error(client.get("/api/v1/no-such-thing"), 404, "not_found")
    assert_error(client.get("/no-such-page.html"), 404, "not_found")


def test_job_lifecycle_status_and_list(client):
    scene = client.scene_id()
    assert client.get_json("/api/v1/jobs") == {"jobs": []}
    spec = dict(scene=scene, **t.SMALL)
    r = client.post_json("/api/v1/jobs", spec)
    assert r.status == 201, r
    first = r.json()
    assert r.header("Location") == "/api/v1/jobs/" + first["id"]
    assert first["state"] in ("queued", "running"), first
    for k, v in spec.items():
        assert first[k] == v, (k, first)
    # The documented defaults.
    assert (first["strategy"], first["seed"], first["sampler"], first["max_depth"], first["rr_depth"],
            first["triangle_sampling"]) == ("mis", 0, "sobol", 256, 3, "auto"), first

    # The second job takes the other light technique for triangles all the way to the worker.
    second = client.submit(dict(spec, seed=5, strategy="bsdf", priority=-1, triangle_sampling="solid_angle"))
    assert second["id"] != first["id"]

    done = client.wait_job(first["id"])
    assert done["state"] == "done", done
    assert done["samples_done"] == 16 and done["error"] is None, done
    tiles = 2 * 2  # 32x24 in 16-pixel tiles
    passes = 5     # 1, 1, 2, 4, 8 samples
    assert done["tiles_total"] == tiles * passes and done["tiles_done"] == tiles * passes, done
    assert done["elapsed_s"] > 0, done
    assert done["nonfinite_samples"] == 0, done
    assert client.wait_job(second["id"])["state"] == "done"

    jobs = client.get_json("/api/v1/jobs")["jobs"]
    assert [j["id"] for j in jobs] == [first["id"], second["id"]], "GET /jobs lists jobs in submission order"
    assert [j["state"] for j in jobs] == ["done", "done"]
    assert jobs[1]["seed"] == 5 and jobs[1]["strategy"] == "bsdf" and jobs[1]["priority"] == -1
    assert jobs[1]["triangle_sampling"] == "solid_angle"
    assert client.job(first["id"]) == jobs[0], "a finished job's status no longer changes"
    # A different seed renders different pixels.
    assert not np.array_equal(client.rgb(first["id"]), client.rgb(second["id"]))


BAD_JOBS = [
    # (name, body as bytes or dict patch over a valid job, status)
    ("not_json", b'{"scene": ', 400),
    ("not_an_object", b"[1, 2, 3]", 400),
    ("invalid_utf8", b'{"scene": "\xff\xfe"}', 400),
    ("missing_scene", {"scene": None}, 400),
    ("missing_width", {"width": None}, 400),
    ("scene_not_a_string", {"scene": 42}, 400),
    ("width_a_string", {"width": "32"}, 400),
    ("spp_a_bool", {"spp": True}, 400),
    ("width_1e9", {"width": 1e9}, 422),
    ("width_zero", {"width": 0}, 422),
    ("height_huge_int", {"height": 2 ** 70}, 422),
    ("width_fraction", {"width": 31.5}, 422),
    ("spp_minus_one", {"spp": -1}, 422),
    ("spp_over_max_spp", {"spp": 65537}, 422),
    ("too_many_samples", {"width": 8192, "height": 8192, "spp": 65536}, 422),
    ("unknown_strategy", {"strategy": "photon-mapping"}, 422),
    ("unknown_sampler", {"sampler": "halton"}, 422),
    ("unknown_light_units", {"light_units": "lumens"}, 422),
    ("unknown_light_sampler", {"light_sampler": "bvh"}, 422),
    ("mis_compensation_a_string", {"mis_compensation": "on"}, 422),
    ("mis_compensation_a_number", {"mis_compensation": 1}, 422),
    ("unknown_triangle_sampling", {"triangle_sampling": "sphere"}, 422),
    ("unknown_mis_allocation", {"mis_allocation": "optimal"}, 422),
    ("mis_allocation_not_a_string", {"mis_allocation": True}, 400),
    ("triangle_sampling_not_a_string", {"triangle_sampling": 1}, 400),
    ("tile_too_small", {"tile": 2}, 422),
    ("unknown_field", {"colour": "red"}, 422),
    ("probe_settings_without_probe", {"probe_intensity": 2.0}, 422),
    ("negative_probe_intensity", {"probe": "PROBE", "probe_intensity": -1.0}, 422),
    ("unknown_probe_mapping", {"probe": "PROBE", "probe_mapping": "cube"}, 422),
    ("unknown_scene", {"scene": "0" * 64}, 404),
    ("unknown_probe", {"probe": "f" * 64}, 404),
    ("scene_id_with_path", {"scene": "../../etc/passwd"}, 404),
]


@pytest.mark.parametrize("name,bad,status", BAD_JOBS, ids=[b[0] for b in BAD_JOBS])
def test_job_validation(start_server, name, bad, status):
    s = start_server(workers=0)
    c = s.client
    scene = c.scene_id()
    if isinstance(bad, bytes):
        r = c.post("/api/v1/jobs", bad, "application/json")
    else:
        body = dict(scene=scene, **t.SMALL)
        if "PROBE" in bad.values():
            body["probe"] = c.upload_probe(t.read_bytes(t.scene_path("sky.hdr")))["id"]
        for k, v in bad.items():
            if v is None:
                body.pop(k)
            elif v != "PROBE":
                body[k] = v
        r = c.post_json("/api/v1/jobs", body)
    assert_error(r, status)
    assert c.get_json("/api/v1/jobs") == {"jobs": []}, "a rejected job must not be stored"
    assert os.listdir(os.path.join(s.data_dir, "jobs")) == []
    assert c.healthy()


def test_json_body_of_100_mb_is_413(start_server):
    s = start_server(workers=0)
    body = b'{"scene": "' + b"a" * (100 << 20) + b'"}'
    err = assert_error(s.client.post("/api/v1/jobs", body, "application/json", timeout=120), 413, "too_large")
    assert "bytes" in err["message"] or "large" in err["message"], err
    assert s.client.healthy()
    assert s.client.get_json("/api/v1/jobs") == {"jobs": []}


def test_unknown_job_ids_404(client):
    for method, path in [("GET", "/api/v1/jobs/jdeadbeefdeadbee"), ("DELETE", "/api/v1/jobs/jdeadbeefdeadbee"),
                         ("GET", "/api/v1/jobs/jdeadbeefdeadbee/image.exr"),
                         ("GET", "/api/v1/jobs/jdeadbeefdeadbee/image.png"),
                         ("GET", "/api/v1/jobs/jdeadbeefdeadbee/image.png?exposure=1"),
                         ("GET", "/api/v1/jobs/jdeadbeefdeadbee/events"),
                         ("GET", "/api/v1/jobs/%FF%FE")]:
        err = assert_error(client.request(method, path), 404, "not_found")
        assert "does not exist" in err["message"], (path, err)


def test_a_known_endpoint_with_another_method_is_405(client):
    job = client.submit(dict(scene=client.scene_id(), **t.SMALL))["id"]
    for method, path, allowed in [("PUT", "/api/v1/jobs/" + job, "GET, DELETE"),
                                  ("POST", "/api/v1/jobs/%s/image.exr" % job, "GET"),
                                  ("DELETE", "/api/v1/jobs", "GET, POST"),
                                  ("GET", "/api/v1/scenes", "POST"),
                                  ("POST", "/healthz", "GET")]:
        r = client.request(method, path, body=b"" if method in ("PUT", "POST") else None)
        err = assert_error(r, 405, "method_not_allowed")
        assert r.header("Allow") == allowed, (method, path, r.header("Allow"))
        assert method in err["message"] and allowed in err["message"], err
    assert_error(client.request("GET", "/api/v1/nothing/here"), 404, "not_found")
    # Without a body too: the HTTP library refuses a body-less POST before
    # any route sees it, which came back as a bare 400.
    for method, path, allowed in [("POST", "/api/v1/workers", "GET"), ("POST", "/metrics", "GET"),
                                  ("POST", "/api/v1/jobs/" + job, "GET, DELETE")]:
        r = client.request(method, path)
        assert_error(r, 405, "method_not_allowed")
        assert r.header("Allow") == allowed, (method, path, r.header("Allow"))
    err = assert_error(client.request("POST", "/api/v1/jobs"), 400, "bad_request")
    assert "body" in err["message"], err


def test_cancelling_a_job_hands_its_worker_to_the_next_at_once(start_server):
    """A cancelled job's worker slots go to the job waiting behind it then,
    not at the next result or submit (none may come: the worker sat idle
    and the waiting job stayed queued)."""
    s = start_server(workers=1, extra_args=["--threads-per-worker", "1"])
    c = s.client
    scene = c.scene_id()
    running = c.submit(dict(scene=scene, width=64, height=64, spp=65536, tile=64))["id"]
    c.wait_samples(running, 1)
    waiting = c.submit(dict(scene=scene, priority=-1, **t.SMALL))["id"]
    assert c.job(waiting)["state"] == "queued"
    assert c.delete("/api/v1/jobs/" + running).status == 200
    st = c.wait_job(waiting, timeout=20)
    assert st["state"] == "done", st


def test_images_while_running_and_after(client):
    spec = dict(scene=client.scene_id(), **t.LONG)
    job = client.submit(spec)["id"]
    st = client.wait_samples(job, 2)
    mid = client.rgb(job)
    after = client.job(job)
    assert mid.shape == (32, 48, 3)
    assert np.isfinite(mid).all() and (mid >= 0).all()
    assert mid.max() > 0, "the progressive image must already show the light"
    png = client.get("/api/v1/jobs/%s/image.png?exposure=1.5" % job)
    assert png.status == 200 and png.header("Content-Type") == "image/png"
    assert png.header("Cache-Control") == "no-store"
    assert t.png_size(png.body) == (48, 32)
    for bad in ("abc", "100", "nan", "", "1e400"):
        assert_error(client.get("/api/v1/jobs/%s/image.png?exposure=%s" % (job, bad)), 400, "bad_request")

    final = client.wait_job(job)
    assert final["state"] == "done", final
    image = client.rgb(job)
    t.assert_same_bits(image, t.reference_for(spec, "cornell.glb"), "finished job vs offline render")
    if st["samples_done"] < 128 and after["samples_done"] < 128:
        assert not np.array_equal(mid, image), "the image fetched while running had fewer samples"
    dark = client.get("/api/v1/jobs/%s/image.png?exposure=-4" % job)
    bright = client.get("/api/v1/jobs/%s/image.png?exposure=4" % job)
    plain = client.get("/api/v1/jobs/%s/image.png" % job)
    assert len({dark.body, bright.body, plain.body}) == 3, "exposure must change the preview"
    assert t.png_size(plain.body) == (48, 32)
    # The finished EXR is stable.
    assert client.exr_bytes(job) == client.exr_bytes(job)


def test_cancel_running_job(client):
    scene = client.scene_id()
    job = client.submit(dict(scene=scene, **t.LONG))["id"]
    events = []
    reader = threading.Thread(target=lambda: events.extend(t.sse_events(client, job, timeout=60)))
    reader.start()
    client.wait_samples(job, 2)
    r = client.delete("/api/v1/jobs/" + job)
    assert r.status == 200, r
    assert r.json()["state"] == "canceled"
    reader.join(60)
    assert not reader.is_alive(), "the event stream must end when the job is canceled"
    assert events and events[-1][0] == "canceled", events[-3:]
    assert events[-1][1]["job"] == job
    st = client.job(job)
    assert st["state"] == "canceled" and st["samples_done"] < 128, st
    # Canceling again changes nothing.
    again = client.delete("/api/v1/jobs/" + job)
    assert again.status == 200 and again.json()["state"] == "canceled"
    # The image so far is still there.
    assert client.rgb(job).shape == (32, 48, 3)
    # The worker is free again: a new job runs to the end.
    small = client.submit(dict(scene=scene, **t.SMALL))["id"]
    assert client.wait_job(small, timeout=60)["state"] == "done"
    assert client.job(job)["state"] == "canceled"
    # Canceling a finished job changes nothing either.
    assert client.delete("/api/v1/jobs/" + small).json()["state"] == "done"
    assert 'tessera_jobs{state="canceled"} 1' in client.get("/metrics").body.decode()


def test_canceled_queued_job_never_runs(start_server):
    s = start_server(workers=0)  # nothing renders: the job stays queued
    c = s.client
    job = c.submit(dict(scene=c.scene_id(), **t.SMALL))["id"]
    assert c.job(job)["state"] == "queued"
    assert c.delete("/api/v1/jobs/" + job).json()["state"] == "canceled"
    events = t.sse_events(c, job, timeout=20)
    assert [e for e, _ in events] == ["canceled"], events
    assert c.job(job)["samples_done"] == 0


def parse_prometheus(text):
    """{(name, labels): value}, checking the text format on the way."""
    samples, typed = {}, set()
    line_re = re.compile(r'^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{([a-zA-Z_][a-zA-Z0-9_]*="[^"]*"(,[a-zA-Z_][a-zA-Z0-9_]*="[^"]*")*)?\})? (\S+)$')
    for line in text.splitlines():
        if line.startswith("# TYPE "):
            parts = line.split()
            assert len(parts) == 4 and parts[3] in ("gauge", "counter", "histogram", "summary", "untyped"), line
            typed.add(parts[2])
            continue
        if line.startswith("#") or not line:
            continue
        m = line_re.match(line)
        assert m, "not Prometheus text: %r" % line
        name = m.group(1)
        base = re.sub(r"_(bucket|sum|count)$", "", name)
        assert name in typed or base in typed, "%s has no # TYPE line" % name
        samples[(name, m.group(3) or "")] = float(m.group(5))
    return samples


def test_metrics_prometheus_text(client):
    before = parse_prometheus(client.get("/metrics").body.decode())
    assert before[("tessera_jobs", 'state="done"')] == 0
    assert before[("tessera_samples_total", "")] == 0
    spec = dict(scene=client.scene_id(), **t.SMALL)
    job = client.submit(spec)["id"]
    assert client.wait_job(job)["state"] == "done"
    r = client.get("/metrics")
    assert r.status == 200 and r.header("Content-Type").startswith("text/plain")
    m = parse_prometheus(r.body.decode())
    for state, n in (("done", 1), ("queued", 0), ("running", 0), ("failed", 0), ("canceled", 0)):
        assert m[("tessera_jobs", 'state="%s"' % state)] == n, state
    assert m[("tessera_samples_total", "")] == 32 * 24 * 16
    assert m[("tessera_tasks_queued", "")] == 0 and m[("tessera_tasks_in_flight", "")] == 0
    assert m[("tessera_workers_connected", 'queue="embedded"')] == 1
    assert m[("tessera_duplicate_results_total", "")] == 0
    count = m[("tessera_task_duration_seconds_count", "")]
    assert count == 20, "one observation per rendered task (4 tiles x 5 passes)"
    buckets = sorted(((float(k[1].split('"')[1]), v) for k, v in m.items()
                      if k[0] == "tessera_task_duration_seconds_bucket"), key=lambda x: x[0])
    assert buckets[-1] == (float("inf"), count)
    assert all(a[1] <= b[1] for a, b in zip(buckets, buckets[1:])), "histogram buckets are cumulative"
    assert m[("tessera_task_duration_seconds_sum", "")] > 0


def test_workers_endpoint(start_server):
    s = start_server(workers=2)
    pids = s.worker_pids(wait_for=2)
    body = s.client.get_json("/api/v1/workers")
    assert body["queue"] == "embedded"
    ws = body["workers"]
    assert len(ws) == 2 and len({w["id"] for w in ws}) == 2, ws
    assert sorted(pids) == sorted(w["pid"] for w in ws)
    for w in ws:
        assert w["alive"] is True and w["restarts"] == 0, w
        assert t.pid_alive(w["pid"]) and t._is_tessera_worker(w["pid"]), w
        assert os.getppid() != w["pid"] and w["pid"] != s.proc.pid
        assert 0 <= w["seconds_since_heartbeat"] < 10, w
    # Once a worker has said hello it reports its threads; after a job, its tasks.
    c = s.client
    job = c.submit(dict(scene=c.scene_id(), **t.SMALL))["id"]
    assert c.wait_job(job)["state"] == "done"
    deadline = time.time() + 5  # heartbeats (1 s) settle the counts
    while True:
        ws = c.workers()
        if sum(w["tasks_done"] for w in ws) == 20 or time.time() > deadline:
            break
        time.sleep(0.1)
    assert all(w["threads"] >= 1 for w in ws), ws
    assert sum(w["tasks_done"] for w in ws) == 20, ws
    assert all(w["tasks_held"] == 0 and w["busy_task"] == "" for w in ws), ws
    assert json.loads(c.get("/api/v1/workers").body)["workers"][0]["id"].startswith("local-")
