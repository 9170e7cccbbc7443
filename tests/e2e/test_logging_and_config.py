"""Issue 17, item 6: one log format with a level, time and the job, task or
worker a line is about (text, or one JSON object a line with --log-format
json, which the workers the server starts use too); --listen read by the
same HOST:PORT reader as the rest (atoi took "8080x"); one token-file
format for the server, the worker and the CLI."""
import json
import os
import re
import signal
import subprocess
import time

import tessera_e2e as t


def run_server(*args):
    data = os.path.join(t.new_tmp_dir("config"), "data")
    return subprocess.run([t.SERVER_BIN, "--data", data, "--workers", "0"] + list(args),
                          capture_output=True, text=True, timeout=30)


def test_listen_is_read_as_host_and_port_or_refused():
    for bad, words in [("127.0.0.1:8080x", "must be a number"), ("127.0.0.1:0", "must be a number"),
                       ("127.0.0.1:65536", "must be a number"), ("8080", "HOST:PORT"), (":8080", "HOST:PORT"),
                       ("[::1:8080", "HOST:PORT")]:
        r = run_server("--listen", bad)
        assert r.returncode == 2, (bad, r.returncode, r.stderr)
        assert words in r.stderr and bad in r.stderr, (bad, r.stderr)


def test_log_options_are_checked():
    assert "--log-level must be" in run_server("--log-level", "verbose").stderr
    assert "--log-format must be" in run_server("--log-format", "xml").stderr


def test_text_lines_have_time_level_and_program(start_server):
    server = start_server(workers=1)
    first = server.log().splitlines()[0]
    assert re.match(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z INFO tessera-server: listening on http://", first), first


def test_json_lines_of_the_server_and_its_workers_parse(start_server):
    server = start_server(workers=1, extra_args=["--log-format", "json"])
    c = server.client
    job = c.submit(dict(scene=c.scene_id(), **t.SMALL))["id"]
    assert c.wait_job(job)["state"] == "done"
    (pid,) = server.worker_pids(wait_for=1)
    os.kill(pid, signal.SIGKILL)
    deadline = time.time() + 30
    while "restarting it" not in server.log():
        assert time.time() < deadline, server.log()
        time.sleep(0.05)
    lines = [json.loads(line) for line in server.log().splitlines() if line.strip()]
    assert all({"time", "level", "program", "msg"} <= set(l) for l in lines), lines
    assert lines[0]["level"] == "info" and lines[0]["msg"].startswith("listening on http://")
    death = [l for l in lines if "restarting it" in l["msg"]]
    assert death and death[0]["level"] == "warn" and death[0]["worker"], death


def test_a_server_token_file_serves_the_worker_and_the_cli(start_server, tmp_path):
    # The server's file, with scopes and comments: a farm worker and the CLI
    # given the same file both use its first token.
    token = "f" * 24
    tokens = tmp_path / "tokens"
    tokens.write_text("# farm\n%s admin  # workers and the CLI\n%s view\n" % (token, "v" * 24))
    server = start_server(workers=0, extra_args=["--token-file", str(tokens)])
    server.client.token = token
    cli = os.path.join(t.BIN_DIR, "tessera")
    r = subprocess.run([cli, "--server", server.url, "--token-file", str(tokens), "workers"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    # The worker asks the server (with the token) which queue it runs: the
    # answer, embedded, says the token was taken.
    r = subprocess.run([t.WORKER_BIN, "--server", server.url, "--token-file", str(tokens)],
                       capture_output=True, text=True, timeout=60)
    assert "runs the embedded queue" in r.stderr, r.stderr
    r = subprocess.run([t.WORKER_BIN, "--server", server.url, "--token-file", str(tmp_path / "none")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "cannot read the token file" in r.stderr, r.stderr
