"""Issue 16, item 4: quotas. Queued jobs are limited overall and per token
(1000 huge jobs were taken before, at 1.3 MB of server memory each), the data
folder has a quota (a 507 that says why), and scenes and probes can be
deleted, except while a job that has not ended uses them."""
import os
import time

import tessera_e2e as t
from tessera_e2e import assert_error

A = "submit-token-a-0123456789abcdef"
B = "submit-token-b-0123456789abcdef"


def test_queued_jobs_are_limited_overall(start_server):
    s = start_server(workers=0, extra_args=["--max-queued-jobs", "2"])  # nothing runs: jobs stay queued
    c = s.client
    spec = dict(scene=c.scene_id(), **t.SMALL)
    first = c.submit(spec)["id"]
    c.submit(spec)
    err = assert_error(c.post_json("/api/v1/jobs", spec), 429, "too_many_jobs")
    assert "--max-queued-jobs 2" in err["message"], err
    assert len(c.get_json("/api/v1/jobs")["jobs"]) == 2
    assert c.delete("/api/v1/jobs/" + first).status == 200  # a canceled job is not queued
    c.submit(spec)


def test_queued_jobs_are_limited_per_token(start_server, scratch):
    tokens = scratch / "tokens"
    tokens.write_text("%s submit\n%s submit\n" % (A, B))
    s = start_server(workers=0, extra_args=["--token-file", str(tokens), "--max-queued-jobs-per-token", "1"])
    a, b = t.Client(s.url, token=A), t.Client(s.url, token=B)
    spec = dict(scene=a.scene_id(), **t.SMALL)
    a.submit(spec)
    err = assert_error(a.post_json("/api/v1/jobs", spec), 429, "too_many_jobs")
    assert "this token" in err["message"], err
    b.submit(spec)  # another token's share is its own


def test_the_data_folder_has_a_quota(start_server):
    s = start_server(workers=0, extra_args=["--max-storage-gb", "0.0005"])  # 500 kB
    c = s.client
    c.upload_probe(t.read_bytes(t.scene_path("sky.pfm")))  # 393 kB
    err = assert_error(c.post("/api/v1/scenes", t.read_bytes(t.scene_path("probe_scene.glb")), "model/gltf-binary"),
                       507, "quota")
    assert "--max-storage-gb" in err["message"] and "MB" in err["message"], err
    assert os.listdir(os.path.join(s.data_dir, "scenes")) == []
    scene = c.scene_id()  # 9 kB still fits
    err = assert_error(c.post_json("/api/v1/jobs", dict(scene=scene, width=4096, height=4096, spp=1)), 507, "quota")
    assert "this job" in err["message"], err
    assert c.get_json("/api/v1/jobs") == {"jobs": []}
    c.submit(dict(scene=scene, **t.SMALL))


def test_assets_are_deleted_unless_a_live_job_uses_them(start_server):
    s = start_server(workers=0)
    c = s.client
    scene = c.scene_id()
    probe = c.upload_probe(t.read_bytes(t.scene_path("sky.hdr")))["id"]
    job = c.submit(dict(scene=scene, probe=probe, **t.SMALL))["id"]  # queued for ever: no workers
    for kind, asset_id in (("scenes", scene), ("probes", probe)):
        err = assert_error(c.delete("/api/v1/%s/%s" % (kind, asset_id)), 409, "in_use")
        assert job in err["message"], err
        assert c.get("/api/v1/%s/%s" % (kind, asset_id)).status == 200
    assert c.delete("/api/v1/jobs/" + job).status == 200
    for kind, asset_id in (("scenes", scene), ("probes", probe)):
        r = c.delete("/api/v1/%s/%s" % (kind, asset_id))
        assert r.status == 200 and r.json() == {"id": asset_id, "deleted": True}, r
        assert_error(c.get("/api/v1/%s/%s" % (kind, asset_id)), 404)
        assert_error(c.get("/api/v1/%s/%s/data" % (kind, asset_id)), 404)
        assert_error(c.delete("/api/v1/%s/%s" % (kind, asset_id)), 404)
        assert os.listdir(os.path.join(s.data_dir, kind)) == []
    # A job naming a deleted scene is refused; uploading it again brings it back.
    assert_error(c.post_json("/api/v1/jobs", dict(scene=scene, **t.SMALL)), 404)
    assert c.scene_id() == scene


def test_a_job_is_purged_at_once_or_after_keep_jobs_days(start_server):
    s = start_server(workers=1, extra_args=["--keep-jobs-days", "0.00003"])  # 2.6 s
    c = s.client
    scene = c.scene_id()
    running = c.submit(dict(scene=scene, **t.LONG))["id"]
    c.wait_samples(running, 1)
    # purge=1 cancels a live job and removes it with its files.
    r = c.delete("/api/v1/jobs/%s?purge=1" % running)
    assert r.status == 200 and r.json() == {"id": running, "purged": True}, r
    assert_error(c.get("/api/v1/jobs/" + running), 404)
    assert_error(c.get("/api/v1/jobs/%s/image.exr" % running), 404)
    assert running not in os.listdir(os.path.join(s.data_dir, "jobs"))
    # An ended job stays --keep-jobs-days, then goes with its files.
    done = c.submit(dict(scene=scene, **t.SMALL))["id"]
    assert c.wait_job(done)["state"] == "done"
    assert c.get("/api/v1/jobs/%s/image.exr" % done).status == 200
    deadline = time.time() + 60
    while c.get("/api/v1/jobs/" + done).status != 404:
        assert time.time() < deadline, "an ended job outlived --keep-jobs-days"
        time.sleep(0.2)
    assert done not in os.listdir(os.path.join(s.data_dir, "jobs")) and os.listdir(os.path.join(s.data_dir, "tmp")) == []
    # A restart finds neither.
    s.kill()
    s2 = start_server(workers=0, data_dir=s.data_dir)
    assert s2.client.get_json("/api/v1/jobs") == {"jobs": []}


def flat_hdr(width, height):
    """A run-length encoded Radiance file: a few MB that decode to width*height texels."""
    runs = b""
    left = width
    while left:
        n = min(127, left)
        runs += bytes([128 + n, 128])
        left -= n
    line = bytes([2, 2, width >> 8, width & 255]) + runs * 4
    return b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (height, width) + line * height


def test_validations_at_once_are_limited_and_the_rest_refused(start_server):
    import threading
    s = start_server(workers=0, extra_args=["--max-validations", "1", "--max-waiting-uploads", "0"])
    c = s.client
    slow = flat_hdr(3000, 3000)  # 9 Mpx: seconds to validate
    results = []
    first = threading.Thread(target=lambda: results.append(c.post("/api/v1/probes", slow, "application/octet-stream",
                                                                   timeout=300)))
    first.start()
    try:
        deadline = time.time() + 60
        while "tessera_http_uploads 1" not in c.get("/metrics").body.decode():
            assert time.time() < deadline and first.is_alive(), "the first upload never reached its validation"
            time.sleep(0.01)
        r = c.post("/api/v1/probes", t.read_bytes(t.scene_path("sky.hdr")), "application/octet-stream")
        err = assert_error(r, 503, "unavailable")
        assert r.header("Retry-After") == "5" and "validating" in err["message"], err
        assert c.healthy() and c.get("/api/v1/jobs").status == 200  # the rest of the API is not held up
    finally:
        first.join(300)
    assert results and results[0].status == 201, results
    assert c.upload_probe(t.read_bytes(t.scene_path("sky.hdr")))["width"] == 256  # room again
