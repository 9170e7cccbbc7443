"""The OpenAPI document (docs/openapi.yaml) against a real tessera-server:
the server serves the same document; Schemathesis, with a fixed seed, runs
its examples, coverage, fuzzing and stateful phases over every operation and
finds no response that breaks the document and no 5xx; methods a path does
not take get 405.

Runs in tests/contract/.venv (Schemathesis, pinned), which also sees
Debian's python3 packages for the e2e harness (tests/e2e/tessera_e2e.py).
"""
import json
import os
import socket
import subprocess
import sys
import urllib.request

import pytest
import yaml

import tessera_e2e as t

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.join(HERE, "..", "..")
DOCUMENT = os.path.join(SOURCE, "docs", "openapi.yaml")
TOKEN = "contract-test-token-0123456789"
SCHEMATHESIS = os.path.join(os.path.dirname(sys.executable), "schemathesis")


def document():
    with open(DOCUMENT, encoding="utf-8") as f:
        return yaml.safe_load(f)


@pytest.fixture
def server():
    """Small limits, so that the jobs Schemathesis makes finish in moments
    (and their event streams with them)."""
    s = t.Server(workers=1, token=TOKEN, name="contract",
                 extra_args=["--max-size", "48", "--max-spp", "16", "--max-upload-mb", "1"])
    s.start()
    yield s
    s.stop()


def test_the_server_serves_the_document(server):
    r = server.client.get("/api/v1/openapi.json")
    assert r.status == 200, r
    assert r.header("Content-Type").startswith("application/json")
    assert r.json() == document()
    # Like the rest of the API, behind the token.
    assert server.client.get("/api/v1/openapi.json", token="wrong-token-0123456789").status == 401


def test_schemathesis_finds_nothing(server, tmp_path):
    served = tmp_path / "openapi.json"
    served.write_bytes(server.client.get("/api/v1/openapi.json").body)
    env = dict(os.environ, SCHEMATHESIS_HOOKS=os.path.join(HERE, "hooks.py"))
    args = [SCHEMATHESIS, "--config-file", os.path.join(HERE, "schemathesis.toml"), "run", str(served),
            "--url", server.url, "-H", "Authorization: Bearer " + TOKEN, "--no-color",
            # use_after_free: DELETE cancels, the job stays (see schemathesis.toml).
            "--checks", "all", "--exclude-checks", "use_after_free",
            "--report", "junit", "--report-junit-path", str(tmp_path / "junit.xml")]
    p = subprocess.run(args, capture_output=True, text=True, timeout=300, env=env, cwd=str(tmp_path))
    out = p.stdout + p.stderr
    print(out[-20000:])
    assert p.returncode == 0, "Schemathesis found responses that break docs/openapi.yaml (above)"
    # It really ran every phase and every operation.
    operations = sum(len([m for m in item if m in ("get", "post", "delete")]) for item in document()["paths"].values())
    assert "Tested: %d" % operations in out, out[-3000:]
    for phase in ("Examples", "Coverage", "Fuzzing", "Stateful"):
        assert "✅ " + phase in out, "phase %s did not pass:\n%s" % (phase, out[-3000:])


def test_job_events_match_the_event_schemas(server):
    """Each event of a real job's stream, against the document's schemas
    (Schemathesis reads streams of the jobs it makes; here every kind but
    failed is seen for sure)."""
    import jsonschema_rs

    doc = document()
    c = server.client

    def validate(name, data):
        schema = {"$ref": "#/components/schemas/" + name, "components": doc["components"]}
        jsonschema_rs.validator_for(schema).validate(data)

    scene = c.scene_id()
    job = c.submit(dict(t.SMALL, scene=scene, width=16, height=12, spp=8))
    validate("Job", job)
    events = t.sse_events(c, job["id"], with_ids=True)
    assert [e[0] for e in events].count("progress") == 4 and events[-1][0] == "done", events
    kinds = {"progress": "ProgressMessage", "preview": "PreviewMessage", "done": "EndMessage"}
    for name, data, event_id in events:
        validate(kinds[name], {"event": name, "id": event_id, "data": json.dumps(data)})
        validate({"progress": "ProgressEvent", "preview": "PreviewEvent", "done": "EndEvent"}[name], data)
    canceled = c.submit(dict(scene=scene, width=48, height=48, spp=16))
    c.delete("/api/v1/jobs/" + canceled["id"])
    end = t.sse_events(c, canceled["id"])[-1]
    assert end[0] in ("canceled", "done"), end
    validate("EndEvent", end[1])
    validate("Job", c.job(canceled["id"]))
    validate("Workers", c.get_json("/api/v1/workers"))


def methods_of(item):
    return sorted(m.upper() for m in item if m in ("get", "post", "delete", "put", "patch"))


def concrete(path):
    return path.replace("{id}", "j0000000000000000").replace("{name}", "x.bin").replace("{file}", "app.js")


# Every method on every path, where Schemathesis leaves some out
# (schemathesis.toml); without a body (test_a_405_leaves_its_connection_usable).
@pytest.mark.parametrize("method", ["PUT", "PATCH", "POST", "DELETE", "GET"])
def test_other_methods_get_405(server, method):
    for path, item in document()["paths"].items():
        allowed = methods_of(item)
        if method in allowed:
            continue
        req = urllib.request.Request(server.url + concrete(path), method=method, headers={"Authorization": "Bearer " + TOKEN})
        try:
            urllib.request.urlopen(req, timeout=10)
            raise AssertionError("%s %s was accepted" % (method, path))
        except urllib.error.HTTPError as e:
            assert e.code == 405, "%s %s: %d %s" % (method, path, e.code, e.read())
            assert sorted(m.strip() for m in e.headers["Allow"].split(",")) == allowed, (path, e.headers["Allow"])


# A method the server does not know (QUERY, as Schemathesis sends) is a 405
# too (cpp-httplib, the HTTP layer before Beast, answered 400).
def test_unknown_methods_get_405(server):
    req = urllib.request.Request(server.url + "/api/v1/jobs", method="QUERY", headers={"Authorization": "Bearer " + TOKEN})
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(req, timeout=10)
    assert e.value.code == 405


# A request refused before its body is read (a 405 to a request with a
# body) says "Connection: close" and closes once answered: the unread body is
# never taken for the next request (cpp-httplib, before Beast, kept the
# connection and parsed the body's bytes as one: the request that really
# came next got no answer, or a 400 "malformed request"). A new connection
# is served as usual.
def test_a_405_leaves_no_body_behind(server):
    body = b"PF\n1 1\n-1.0\nAAAAAAAAAAAA"
    with socket.create_connection(("127.0.0.1", server.port), timeout=5) as s:
        s.sendall(b"PUT /api/v1/probes HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer %s\r\n"
                  b"Content-Type: application/octet-stream\r\nContent-Length: %d\r\n\r\n%s"
                  b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n" % (TOKEN.encode(), len(body), body))
        answer = b""
        closed = False
        try:
            while True:
                chunk = s.recv(65536)
                if not chunk:
                    closed = True
                    break
                answer += chunk
        except (socket.timeout, ConnectionResetError):
            pass
    assert answer.startswith(b"HTTP/1.1 405"), answer
    assert b"\r\nConnection: close\r\n" in answer, answer
    assert answer.count(b"HTTP/1.1 ") == 1, answer
    assert closed, answer
    assert server.client.get("/healthz").status == 200


# The exposure's range is checked before it is rounded to single precision:
# 64.00000000000001 (64 as a float) is refused too.
def test_an_exposure_past_64_stops_is_refused(server):
    job = server.client.submit(dict(t.SMALL, scene=server.client.scene_id(), width=8, height=8, spp=1))["id"]
    server.client.wait_job(job)
    assert server.client.get("/api/v1/jobs/%s/image.png?exposure=64.5" % job).status == 400
    assert server.client.get("/api/v1/jobs/%s/image.png?exposure=64.00000000000001" % job).status == 400
