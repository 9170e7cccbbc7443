"""Issue 16, item 3: token scopes and the page's session (README
"Security"). A token file holds `TOKEN SCOPE` lines (view < submit < admin;
a bare token is admin, as before); `Bearer` in any case; no token in URLs:
the page exchanges its token once for an HttpOnly, SameSite=Strict cookie."""
import os

import tessera_e2e as t
from tessera_e2e import assert_error

VIEW = "view-token-0123456789abcdef"
SUBMIT = "submit-token-0123456789abcdef"
OTHER = "other-submit-token-0123456789"
ADMIN = "admin-token-0123456789abcdef"


def scoped_server(start_server, scratch):
    path = scratch / "tokens"
    path.write_text("# who may do what\n%s view\n%s submit\n%s submit  # a second user\n%s admin\n" % (
        VIEW, SUBMIT, OTHER, ADMIN))
    s = start_server(workers=1, extra_args=["--token-file", str(path)])
    return s, {name: t.Client(s.url, token=tok) for name, tok in
               (("view", VIEW), ("submit", SUBMIT), ("other", OTHER), ("admin", ADMIN))}


def test_each_scope_does_what_it_may_and_no_more(start_server, scratch):
    s, c = scoped_server(start_server, scratch)
    glb = t.read_bytes(t.scene_path("cornell.glb"))
    # view: reads, never writes.
    assert c["view"].get("/api/v1/jobs").status == 200
    err = assert_error(c["view"].post("/api/v1/scenes", glb, "model/gltf-binary"), 403, "forbidden")
    assert "view" in err["message"] and "submit" in err["message"], err
    assert os.listdir(os.path.join(s.data_dir, "scenes")) == []
    # submit: uploads, submits, cancels its own jobs only; no workers list.
    scene = c["submit"].scene_id()
    assert_error(c["view"].post_json("/api/v1/jobs", dict(scene=scene, **t.SMALL)), 403, "forbidden")
    mine = c["submit"].submit(dict(scene=scene, **t.LONG))["id"]
    theirs = c["other"].submit(dict(scene=scene, **t.LONG))["id"]
    assert c["view"].job(mine)["state"] in ("queued", "running")
    assert_error(c["view"].delete("/api/v1/jobs/" + mine), 403, "forbidden")
    assert_error(c["submit"].delete("/api/v1/jobs/" + theirs), 403, "forbidden")
    assert c["submit"].job(theirs)["state"] in ("queued", "running")
    assert c["submit"].delete("/api/v1/jobs/" + mine).status == 200
    assert_error(c["submit"].get("/api/v1/workers"), 403, "forbidden")
    # admin: everything.
    assert c["admin"].get("/api/v1/workers").status == 200
    assert c["admin"].delete("/api/v1/jobs/" + theirs).status == 200
    assert c["view"].job(theirs)["state"] == "canceled"


def test_ownership_outlives_a_restart(start_server, scratch):
    s, c = scoped_server(start_server, scratch)
    job = c["submit"].submit(dict(scene=c["submit"].scene_id(), **t.LONG))["id"]
    s.kill()
    s2 = start_server(workers=0, data_dir=s.data_dir, extra_args=s.extra_args)
    assert_error(t.Client(s2.url, token=OTHER).delete("/api/v1/jobs/" + job), 403, "forbidden")
    assert t.Client(s2.url, token=SUBMIT).delete("/api/v1/jobs/" + job).status == 200


def test_bearer_in_any_case_and_no_token_in_urls(start_server, scratch):
    s, c = scoped_server(start_server, scratch)
    anon = t.Client(s.url)
    for scheme in ("Bearer", "bearer", "BEARER", "bEaReR"):
        assert anon.get("/api/v1/jobs", headers={"Authorization": "%s %s" % (scheme, VIEW)}).status == 200, scheme
    for path in ("/api/v1/jobs?token=" + ADMIN, "/metrics?token=" + ADMIN):
        assert_error(anon.get(path), 401, "unauthorized")
    assert_error(anon.post("/api/v1/scenes?token=" + ADMIN, t.read_bytes(t.scene_path("cornell.glb")),
                           "model/gltf-binary"), 401)


def test_the_page_session_is_an_httponly_strict_cookie(start_server, scratch):
    s, c = scoped_server(start_server, scratch)
    anon = t.Client(s.url)
    assert_error(anon.post("/api/v1/session", b"", "application/json"), 401)
    assert_error(anon.post("/api/v1/session", b"", "application/json", headers={"Authorization": "Bearer nope-nope-nope-nope"}), 401)
    r = c["submit"].post("/api/v1/session", b"", "application/json")
    assert r.status == 200 and r.json()["scope"] == "submit", r
    cookie = r.header("Set-Cookie")
    assert cookie.startswith("tessera_session=") and "HttpOnly" in cookie and "SameSite=Strict" in cookie, cookie
    assert SUBMIT not in cookie
    session = {"Cookie": cookie.split(";", 1)[0]}
    # The cookie stands for the token: images, event streams, submits.
    job = anon.post_json("/api/v1/jobs", dict(scene=c["submit"].scene_id(), **t.SMALL), headers=session)
    assert job.status == 201, job
    job = job.json()["id"]
    events = t.sse_events(anon, job, timeout=60, headers=session)
    assert events[-1][0] == "done"
    assert anon.get("/api/v1/jobs/%s/image.png" % job, headers=session).status == 200
    assert anon.get("/api/v1/session", headers=session).json()["scope"] == "submit"
    assert_error(anon.get("/api/v1/workers", headers=session), 403)
    # A forged or ended session is nothing.
    assert_error(anon.get("/api/v1/jobs", headers={"Cookie": "tessera_session=" + "0" * 64}), 401)
    out = anon.delete("/api/v1/session", headers=session)
    assert out.status == 200 and "Max-Age=0" in out.header("Set-Cookie")
    assert_error(anon.get("/api/v1/jobs", headers=session), 401)


def test_token_file_lines_are_checked(scratch):
    import subprocess
    for text, word in (("%s superuser\n" % ADMIN, "superuser"), ("short admin\n", "16 characters"),
                       ("%s admin extra\n" % ADMIN, "line 1"), ("# only a comment\n", "no token")):
        path = scratch / "tokens"
        path.write_text(text)
        p = subprocess.run([t.SERVER_BIN, "--listen", "127.0.0.1:%d" % t.free_port(), "--data", str(scratch / "d"),
                            "--workers", "0", "--token-file", str(path)], capture_output=True, timeout=20)
        assert p.returncode == 2 and word in p.stderr.decode(), (text, p.stderr)
