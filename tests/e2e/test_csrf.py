"""Issue 16, item 2: CSRF and DNS-rebinding defences, token or not
(README "Security"). A page of another site made a browser upload a scene
and render a job on a loopback server (text/plain bodies were read as JSON,
so no preflight), and a rebinding page (its own name resolving to 127.0.0.1)
could read and cancel jobs; the page could be framed and sniffed."""
import json
import os

import tessera_e2e as t
from tessera_e2e import assert_error


def jobs_stored(server):
    return os.listdir(os.path.join(server.data_dir, "jobs"))


def test_a_json_route_takes_only_application_json(client, server):
    scene = client.scene_id()
    body = json.dumps(dict(scene=scene, **t.SMALL)).encode()
    for ctype in ("text/plain", "application/x-www-form-urlencoded", "multipart/form-data; boundary=x",
                  "text/plain; charset=application/json"):
        err = assert_error(client.post("/api/v1/jobs", body, ctype), 415, "unsupported_media_type")
        assert "application/json" in err["message"], err
    assert jobs_stored(server) == [] and client.get_json("/api/v1/jobs") == {"jobs": []}
    assert client.post("/api/v1/jobs", body, "application/json; charset=utf-8").status == 201


def test_state_changing_requests_from_another_origin_are_refused(client, server):
    glb = t.read_bytes(t.scene_path("cornell.glb"))
    evil = {"Origin": "http://evil.example"}
    for origin in ("http://evil.example", "null", "http://127.0.0.1:1", "https://localhost.evil.example"):
        r = client.post("/api/v1/scenes", glb, "model/gltf-binary", headers={"Origin": origin})
        assert_error(r, 403, "cross_origin")
    assert os.listdir(os.path.join(server.data_dir, "scenes")) == [], "a cross-origin upload was stored"
    # The server's own page may (its Origin is the Host it talks to).
    own = {"Origin": server.url}
    scene = client.post("/api/v1/scenes", glb, "model/gltf-binary", headers=own)
    assert scene.status == 201, scene
    spec = json.dumps(dict(scene=scene.json()["id"], **t.LONG)).encode()
    assert_error(client.post("/api/v1/jobs", spec, "application/json", headers=evil), 403, "cross_origin")
    assert jobs_stored(server) == []
    job = client.post("/api/v1/jobs", spec, "application/json", headers=own).json()["id"]
    assert_error(client.delete("/api/v1/jobs/" + job, headers=evil), 403, "cross_origin")
    assert client.job(job)["state"] in ("queued", "running")
    # Reading is no state change: a cross-origin GET is answered (and the
    # browser keeps it from the other page: no CORS header).
    r = client.get("/api/v1/jobs/" + job, headers=evil)
    assert r.status == 200 and r.header("Access-Control-Allow-Origin") is None
    assert client.delete("/api/v1/jobs/" + job, headers=own).status == 200


def test_a_host_that_is_not_this_server_is_refused(start_server):
    s = start_server(workers=0, extra_args=["--public-host", "render.example,farm.example"])
    c = s.client
    for host in ("evil.example", "evil.example:%d" % s.port, "localhost.evil.example", "127.0.0.1.evil.example"):
        err = assert_error(c.get("/api/v1/jobs", headers={"Host": host}), 403, "host_not_allowed")
        assert "--public-host" in err["message"], err
        assert_error(c.get("/", headers={"Host": host}), 403, "host_not_allowed")
    for host in ("localhost:%d" % s.port, "127.0.0.1:%d" % s.port, "[::1]:%d" % s.port, "10.1.2.3",
                 "render.example:%d" % s.port, "FARM.example"):
        assert c.get("/api/v1/jobs", headers={"Host": host}).status == 200, host


def test_every_answer_says_nosniff_and_the_page_cannot_be_framed(client):
    page = client.get("/")
    assert page.status == 200
    csp = page.header("Content-Security-Policy") or ""
    assert "frame-ancestors 'none'" in csp and "script-src 'self'" in csp and "default-src 'self'" in csp, csp
    assert "unsafe-inline" not in csp and "unsafe-eval" not in csp, csp
    assert page.header("X-Frame-Options") == "DENY"
    for path in ("/", "/app.js", "/api/v1/jobs", "/api/v1/nothing", "/healthz"):
        assert client.get(path).header("X-Content-Type-Options") == "nosniff", path
