"""CONTRACT "Binaries": --token-file (bearer tokens) and the refusal to listen
beyond loopback without one."""
import os
import subprocess

import tessera_e2e as t
from tessera_e2e import assert_error

TOKEN = "e2e-secret-token-0123456789abcdef"


def test_token_required_for_api_and_metrics(start_server):
    s = start_server(workers=1, token=TOKEN)
    anon = t.Client(s.client.base_url)
    wrong = t.Client(s.client.base_url, token=TOKEN[:-1] + "X")
    glb = t.read_bytes(t.scene_path("cornell.glb"))

    for c in (anon, wrong):
        for method, path in [("GET", "/api/v1/jobs"), ("GET", "/api/v1/workers"), ("GET", "/metrics"),
                             ("GET", "/api/v1/jobs/jdeadbeefdeadbee")]:
            r = c.request(method, path)
            assert_error(r, 401, "unauthorized")
            assert r.header("WWW-Authenticate") == "Bearer"
        assert_error(c.post("/api/v1/scenes", glb, "model/gltf-binary"), 401)
    # A token in another scheme is no token.
    r = anon.get("/api/v1/jobs", headers={"Authorization": "Basic " + TOKEN})
    assert_error(r, 401)
    assert os.listdir(os.path.join(s.data_dir, "scenes")) == [], "unauthenticated uploads must store nothing"

    # Health checks and the page stay open.
    assert anon.get("/healthz").status == 200
    assert anon.get("/").status == 200

    c = s.client  # with the right token
    scene = c.upload_scene(glb)["id"]
    spec = dict(scene=scene, **t.SMALL)
    job = c.submit(spec)["id"]
    events = t.sse_events(c, job, timeout=60)
    assert events[-1][0] == "done"
    assert c.get("/metrics").status == 200
    t.assert_same_bits(c.rgb(job), t.reference_for(spec, "cornell.glb"), "job on a token server")
    # A token never travels in a URL (issue 16): ?token= is no credential;
    # the page exchanges its token for a session cookie (test_scopes.py).
    assert_error(anon.get("/api/v1/jobs/%s/events?token=%s" % (job, TOKEN)), 401)
    assert_error(anon.get("/api/v1/jobs/%s/events?token=wrong" % job), 401)
    assert_error(anon.get("/api/v1/jobs/%s/image.exr" % job), 401)
    assert_error(anon.delete("/api/v1/jobs/" + job), 401)
    assert c.job(job)["state"] == "done"


def run_server(args, timeout=20):
    return subprocess.run([t.SERVER_BIN] + args, capture_output=True, timeout=timeout)


def test_non_loopback_listen_without_token_exits(scratch):
    tmp_path = scratch
    port = t.free_port()
    p = run_server(["--listen", "0.0.0.0:%d" % port, "--data", str(tmp_path / "data"), "--workers", "0"])
    assert p.returncode != 0
    msg = p.stderr.decode()
    assert "token" in msg and "0.0.0.0" in msg, msg
    assert len(msg.strip().splitlines()) == 1, "one clear line: %r" % msg


def test_bad_token_files_exit(scratch):
    tmp_path = scratch
    short = tmp_path / "short"
    short.write_text("abc\n")
    p = run_server(["--listen", "127.0.0.1:%d" % t.free_port(), "--data", str(tmp_path / "d"), "--token-file", str(short)])
    assert p.returncode == 2 and "16 characters" in p.stderr.decode(), p.stderr
    p = run_server(["--listen", "127.0.0.1:%d" % t.free_port(), "--data", str(tmp_path / "d"),
                    "--token-file", str(tmp_path / "missing")])
    assert p.returncode == 2 and "missing" in p.stderr.decode(), p.stderr
    p = run_server(["--listen", "127.0.0.1", "--data", str(tmp_path / "d")])
    assert p.returncode == 2 and "HOST:PORT" in p.stderr.decode(), p.stderr
