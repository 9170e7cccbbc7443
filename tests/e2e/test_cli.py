"""The `tessera` CLI (BUILD/bin/tessera) against a real server: submit
uploads only what the server lacks (content ids match the server's, a .glb
and a multi-file .gltf), --watch follows the job in plain lines off a
terminal and as a progress bar on one, get downloads the image bit for bit,
jobs / cancel / workers, and the token from --token-file or TESSERA_TOKEN."""
import os
import pty
import subprocess
import sys

import tessera_e2e as t

CLI = os.path.join(t.BIN_DIR, "tessera")


def tessera(server, *args, token=None, env=None, timeout=120):
    e = dict(os.environ, TESSERA_SERVER=server.url)
    e.pop("TESSERA_TOKEN", None)
    if token:
        e["TESSERA_TOKEN"] = token
    e.update(env or {})
    return subprocess.run([sys.executable, CLI] + list(args), capture_output=True, text=True, timeout=timeout, env=e)


def test_submit_watch_get_with_a_probe(server, scratch):
    scene, probe = t.scene_path("probe_scene.glb"), t.scene_path("sky.hdr")
    p = tessera(server, "submit", scene, "--probe", probe, "--width", "40", "--height", "30", "--spp", "16",
                "--seed", "3", "--mis-allocation", "adaptive", "--watch")
    assert p.returncode == 0, p
    lines = p.stdout.splitlines()
    job = lines[0]
    assert job.startswith("j") and len(job) == 16, p.stdout
    # Off a terminal: one plain line per pass (1, 1, 2, 4, 8 spp), then the end.
    progress = [l for l in lines if l.startswith("progress: ")]
    assert len(progress) == 5, p.stdout
    assert "16/16 spp" in progress[-1] and "ETA 0 s" in progress[-1] and "error " in progress[-1], progress
    assert "Msamples/s" in progress[-1]
    assert lines[-1].startswith("done after "), p.stdout
    assert "uploaded" in p.stderr and "?job=" + job in p.stderr, p.stderr
    status = server.client.job(job)
    assert status["state"] == "done" and status["seed"] == 3 and (status["width"], status["height"]) == (40, 30)
    assert status["mis_allocation"] == "adaptive"
    assert status["probe"] and status["scene"]

    exr = scratch / "out.exr"
    g = tessera(server, "get", job, "-o", str(exr))
    assert g.returncode == 0, g
    assert exr.read_bytes() == server.client.exr_bytes(job)
    png = scratch / "out.png"
    assert tessera(server, "get", job, "-o", str(png), "--exposure", "1").returncode == 0
    assert t.png_size(png.read_bytes()) == (40, 30)
    bad = tessera(server, "get", job, "-o", str(scratch / "out.jpg"))
    assert bad.returncode == 1 and ".exr or .png" in bad.stderr

    # The same scene and probe again: nothing is uploaded.
    again = tessera(server, "submit", scene, "--probe", probe, "--width", "8", "--height", "8", "--spp", "1")
    assert again.returncode == 0, again
    assert again.stderr.count("already on the server") == 2, again.stderr
    assert server.client.job(again.stdout.strip())["scene"] == status["scene"]


def test_submit_with_a_target_error_watches_it_to_the_target(server):
    p = tessera(server, "submit", t.scene_path("cornell.glb"), "--width", "48", "--height", "32", "--spp", "256",
                "--tile", "16", "--target-error", "3e-3", "--watch")
    assert p.returncode == 0, p
    lines = p.stdout.splitlines()
    progress = [l for l in lines if l.startswith("progress: ")]
    assert progress and all("(target 3.00e-03)" in l for l in progress[1:]), progress
    assert lines[-1].startswith("done after ") and "reached the target error" in lines[-1], lines[-1]
    status = server.client.job(lines[0])
    assert status["target_error"] == 3e-3 and status["stop_reason"] == "target_error", status


def test_a_multi_file_gltf_is_uploaded_once(server, scratch):
    gltf, blob = t.split_gltf(t.read_bytes(t.scene_path("cornell.gltf")), "cornell.bin")
    (scratch / "cornell.gltf").write_bytes(gltf)
    (scratch / "cornell.bin").write_bytes(blob)
    args = ("submit", str(scratch / "cornell.gltf"), "--width", "8", "--height", "8", "--spp", "1")
    first = tessera(server, *args)
    assert first.returncode == 0 and "uploaded" in first.stderr, first
    second = tessera(server, *args)
    assert second.returncode == 0 and "already on the server" in second.stderr, second
    scene = server.client.job(second.stdout.strip())["scene"]
    assert sorted(server.client.get_json("/api/v1/scenes/" + scene)["files"]) == ["cornell.bin", "cornell.gltf"]
    # A changed buffer is another scene.
    (scratch / "cornell.bin").write_bytes(blob[:-4] + b"\0\0\0\0")
    third = tessera(server, *args)
    assert "uploaded" in third.stderr, third


def test_jobs_cancel_workers(server):
    scene = server.client.scene_id()
    long_job = server.client.submit(dict(t.LONG, scene=scene, spp=65536))["id"]
    listed = tessera(server, "jobs")
    assert listed.returncode == 0 and long_job in listed.stdout and "STATE" in listed.stdout, listed
    c = tessera(server, "cancel", long_job)
    assert c.returncode == 0 and c.stdout.split() == [long_job, "canceled"], c
    assert server.client.job(long_job)["state"] == "canceled"
    w = tessera(server, "watch", long_job)
    assert w.returncode == 1 and w.stdout.startswith("canceled"), w
    k = tessera(server, "workers")
    assert k.returncode == 0 and k.stdout.startswith("queue: embedded") and "local-0" in k.stdout, k
    missing = tessera(server, "cancel", "jffffffffffffffff")
    assert missing.returncode == 1 and "does not exist" in missing.stderr, missing


def test_the_token_from_a_file_or_the_environment(start_server, scratch):
    token = "cli-test-token-0123456789"
    server = start_server(workers=1, token=token)
    refused = tessera(server, "jobs")
    assert refused.returncode == 1 and "401" in refused.stderr, refused
    assert tessera(server, "jobs", token=token).returncode == 0
    token_file = scratch / "token"
    token_file.write_text(token + "\n")
    p = tessera(server, "submit", t.scene_path("cornell.glb"), "--width", "8", "--height", "8", "--spp", "2",
                "--watch", "--token-file", str(token_file))
    assert p.returncode == 0 and p.stdout.splitlines()[-1].startswith("done"), p
    unreadable = tessera(server, "jobs", "--token-file", str(scratch / "nope"))
    assert unreadable.returncode == 1 and "token file" in unreadable.stderr


def test_watch_on_a_terminal_draws_a_progress_bar(server):
    master, slave = pty.openpty()
    env = dict(os.environ, TESSERA_SERVER=server.url, COLUMNS="100")
    proc = subprocess.Popen([sys.executable, CLI, "submit", t.scene_path("cornell.glb"), "--width", "48", "--height", "32",
                             "--spp", "64", "--watch"], stdout=slave, stderr=slave, env=env)
    os.close(slave)
    out = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the other side closed
            break
        if not chunk:
            break
        out += chunk
    assert proc.wait(timeout=60) == 0
    os.close(master)
    text = out.decode()
    frames = [f for f in text.split("\r") if f.startswith("[")]
    assert frames and "100%" in frames[-1] and "64/64 spp" in frames[-1] and "ETA" in frames[-1], text
    assert "#" * 10 in frames[-1], frames[-1]
    assert "progress:" not in text and "done after" in text, text
