"""CONTRACT "Guarantees": worker crashes and server restarts (SIGKILL) change
no bit of a job's final EXR, and nothing accepted is lost."""
import contextlib
import os
import shutil
import subprocess
import time

import pytest

import tessera_e2e as t
import tessera_farm as f


def metric(client, name):
    for line in client.get("/metrics").body.decode().splitlines():
        if line.startswith(name + " "):
            return float(line.split()[1])
    raise AssertionError("no metric " + name)


def test_worker_kill9_mid_job(start_server):
    s = start_server(workers=2)
    c = s.client
    spec = dict(scene=c.scene_id(), **t.LONG)
    job = c.submit(spec)["id"]
    c.wait_samples(job, 2)
    victim = c.kill_a_busy_worker()
    assert c.job(job)["state"] == "running", "the kill must land mid-job"

    # The worker comes back (new process, same slot) ...
    deadline = time.time() + 30
    while True:
        again = next(w for w in c.workers() if w["id"] == victim["id"])
        if again["alive"] and again["restarts"] >= 1 and again["pid"] != victim["pid"]:
            break
        assert time.time() < deadline, "worker %s was not restarted: %s" % (victim["id"], again)
        time.sleep(0.05)
    s.known_worker_pids.add(again["pid"])
    assert t.pid_alive(again["pid"]) and not t.pid_alive(victim["pid"])
    # ... and the job finishes with the bits it would have had anyway.
    st = c.wait_job(job, timeout=180)
    assert st["state"] == "done" and st["samples_done"] == 128, st
    t.assert_same_bits(c.rgb(job), t.reference_for(spec, "cornell.glb"), "job with a killed worker vs offline")
    assert metric(c, "tessera_tasks_lost_total") >= 1
    assert "restarting" in s.log()
    # Both workers work again.
    small = dict(scene=spec["scene"], **t.SMALL)
    j2 = c.submit(small)["id"]
    assert c.wait_job(j2)["state"] == "done"
    t.assert_same_bits(c.rgb(j2), t.reference_for(small, "cornell.glb"), "job after the restart")
    assert all(w["alive"] for w in c.workers())


def test_server_kill9_and_restart_resumes(start_server):
    first = start_server(workers=2)
    c = first.client
    scene = c.scene_id()
    small = dict(scene=scene, **t.SMALL)
    finished = c.submit(small)["id"]
    assert c.wait_job(finished)["state"] == "done"
    finished_exr = c.exr_bytes(finished)
    finished_status = c.job(finished)

    spec = dict(scene=scene, **t.LONG)
    job = c.submit(spec)["id"]
    c.wait_samples(job, 4)
    # The store writes in order: with this checkpoint on disk, the finished job's files are there too.
    before = c.wait_saved(job, 4)
    first.kill()  # SIGKILL: no chance to save anything more
    assert before["state"] == "running" and before["samples_done"] < 128, before
    assert before["samples_saved"] <= before["samples_done"], before
    first.reap_workers()

    second = start_server(workers=2, data_dir=first.data_dir)
    c = second.client
    resumed = c.job(job)
    assert resumed["state"] in ("queued", "running"), resumed
    assert resumed["samples_done"] >= before["samples_saved"], "saved passes must survive the crash: %s vs %s" % (
        resumed, before)

    # The finished job is served as it was.
    again = c.job(finished)
    assert again["state"] == "done" and again["samples_done"] == 16, again
    assert c.exr_bytes(finished) == finished_exr
    t.assert_same_bits(t.rgb(finished_exr), t.reference_for(small, "cornell.glb"), "finished job after restart")
    assert again["elapsed_s"] == finished_status["elapsed_s"]
    assert t.sse_events(c, finished, timeout=20)[-1][0] == "done"
    assert [j["id"] for j in c.get_json("/api/v1/jobs")["jobs"]] == [finished, job]
    assert c.get("/api/v1/scenes/" + scene).status == 200

    # The interrupted job finishes with the same bits as an uninterrupted one.
    st = c.wait_job(job, timeout=180)
    assert st["state"] == "done" and st["samples_done"] == 128, st
    t.assert_same_bits(c.rgb(job), t.reference_for(spec, "cornell.glb"), "resumed job vs offline")

    # New jobs get fresh ids and run after the restart.
    newer = c.submit(small)["id"]
    assert newer not in (finished, job)
    assert c.wait_job(newer)["state"] == "done"
    assert [j["id"] for j in c.get_json("/api/v1/jobs")["jobs"]] == [finished, job, newer]


def test_server_restart_keeps_canceled_and_queued_jobs(start_server):
    first = start_server(workers=0)
    c = first.client
    scene = c.scene_id()
    small = dict(scene=scene, **t.SMALL)
    canceled = c.submit(small)["id"]
    c.delete("/api/v1/jobs/" + canceled)
    queued = c.submit(small)["id"]
    first.kill()

    second = start_server(workers=1, data_dir=first.data_dir)
    c = second.client
    assert c.job(canceled)["state"] == "canceled"
    assert c.wait_job(queued)["state"] == "done"
    t.assert_same_bits(c.rgb(queued), t.reference_for(small, "cornell.glb"), "job queued before the crash")
    assert c.job(canceled)["state"] == "canceled" and c.job(canceled)["samples_done"] == 0


BLOCKED_FILES = ("checkpoint.bin", "image.exr")


def finished_while_the_disk_refuses(start_server):
    """A job that ran while its checkpoints and final image could not be
    written (folders where checkpoint.bin and image.exr go, which rename(2)
    cannot replace, not even as root: a full disk, as far as the server
    knows). Nothing accepted may be lost: the job finishes, says nothing was
    saved, and its image, made from the film that the scheduler dropped once
    the job ended, has every bit."""
    first = start_server(workers=0)
    c = first.client
    spec = dict(scene=c.scene_id(), **t.LONG)
    job = c.submit(spec)["id"]
    first.stop()
    job_dir = os.path.join(first.data_dir, "jobs", job)
    for name in BLOCKED_FILES:
        os.makedirs(os.path.join(job_dir, name, "in-the-way"))

    server = start_server(workers=1, data_dir=first.data_dir)
    c = server.client
    st = c.wait_job(job, timeout=180)
    assert st["state"] == "done" and st["samples_done"] == 128, st
    assert st["samples_saved"] == 0, "no checkpoint landed, and the status must say so: %s" % st
    t.assert_same_bits(c.rgb(job), t.reference_for(spec, "cornell.glb"), "job whose checkpoints failed vs offline")
    assert "stays in memory" in server.log()
    # The final image is written behind the job's end: once its refusal is
    # logged (after its temporary file went), no half-written temporary
    # files are left to fill the disk further. (Listed sooner, under load, the
    # write could still be under way.)
    deadline = time.time() + 60
    while "(the image stays in memory" not in server.log():
        assert time.time() < deadline, "the final image's write was never refused:\n" + server.log()
        time.sleep(0.05)
    # The job's last state.json write may still be under way then (a
    # temporary file that a rename is about to take): a leaked one stays.
    expected = ["checkpoint.bin", "image.exr", "spec.json", "state.json"]
    deadline = time.time() + 30
    while sorted(os.listdir(job_dir)) != expected and time.time() < deadline:
        time.sleep(0.1)
    assert sorted(os.listdir(job_dir)) == expected
    return server, job, spec, job_dir


def make_room(job_dir):
    for name in BLOCKED_FILES:
        shutil.rmtree(os.path.join(job_dir, name))


def test_checkpoints_the_disk_refuses_land_when_it_has_room_again(start_server):
    server, job, spec, job_dir = finished_while_the_disk_refuses(start_server)
    make_room(job_dir)
    # The store tries again 5 s after the first refusal, then 10 s after that.
    assert server.client.wait_saved(job, 128, timeout=40)["samples_saved"] == 128
    # The final image, refused too, is written in the same round of retries.
    f.wait_for("image.exr written after all", lambda: os.path.isfile(os.path.join(job_dir, "image.exr")), 10, 0.1)
    # The store logs a file after it lands: the line can follow the file by a moment.
    f.wait_for("both landings logged", lambda: server.log().count("written after all") >= 2, 10, 0.1)
    assert server.log().count("written after all") == 2
    assert f.metric(server.client, "tessera_unwritten_files") == 0
    server.stop()
    again = start_server(workers=0, data_dir=server.data_dir)
    st = again.client.job(job)
    assert st["state"] == "done" and st["samples_done"] == 128 and st["samples_saved"] == 128, st
    t.assert_same_bits(again.client.rgb(job), t.reference_for(spec, "cornell.glb"), "image.exr written after all")
    os.unlink(os.path.join(job_dir, "image.exr"))  # and the checkpoint, which the image can be made from
    t.assert_same_bits(again.client.rgb(job), t.reference_for(spec, "cornell.glb"), "checkpoint written after all")


def test_a_job_that_ended_without_its_checkpoint_renders_the_rest_again(start_server):
    server, job, spec, job_dir = finished_while_the_disk_refuses(start_server)
    server.kill()  # the film in memory is gone; state.json says done
    server.reap_workers()
    make_room(job_dir)
    again = start_server(workers=1, data_dir=server.data_dir)
    st = again.client.wait_job(job, timeout=180)
    assert st["state"] == "done" and st["samples_done"] == 128, st
    again.client.wait_saved(job, 128)  # written behind the job's end
    assert "rendering the rest again" in again.log()
    t.assert_same_bits(again.client.rgb(job), t.reference_for(spec, "cornell.glb"), "job rendered again")


@contextlib.contextmanager
def data_on_a_small_tmpfs():
    """A data folder on a 16 MiB tmpfs, which fill_disk fills to the last
    byte: a real ENOSPC. Skipped, saying so, where no tmpfs can be mounted."""
    if os.geteuid() != 0:
        print("SKIPPED: needs root to mount a tmpfs (a disk that can be filled)")
        pytest.skip("needs root to mount a tmpfs")
    data = os.path.join(t.new_tmp_dir("full-disk"), "data")
    os.makedirs(data)
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16m", "tmpfs", data], capture_output=True)
    if mounted.returncode != 0:
        print("SKIPPED: cannot mount a tmpfs here: %s" % mounted.stderr.decode(errors="replace"))
        pytest.skip("cannot mount a tmpfs")
    try:
        yield data
    finally:
        subprocess.run(["umount", "-l", data], capture_output=True)


def fill_disk(data):
    """Fills the file system of `data`; returns the filler's path."""
    path = os.path.join(data, "filler")
    with open(path, "wb") as filler:
        chunk = b"\0" * (1 << 16)
        try:
            while True:
                filler.write(chunk)
                filler.flush()
        except OSError:
            pass
    return path


def retries(client, outcome):
    """tessera_write_retries_total for one outcome."""
    return f.metric(client, 'tessera_write_retries_total{outcome="%s"}' % outcome)


def test_a_full_disk_refuses_new_work_with_507_and_keeps_what_it_had(start_server):
    """Uploads and submissions on a full disk are refused with 507 and a
    reason, leave nothing behind, and go through again once there is room;
    the job accepted before is untouched."""
    with data_on_a_small_tmpfs() as data:
        server = start_server(workers=0, data_dir=data)
        c = server.client
        scene = c.scene_id()
        kept = c.submit(dict(scene=scene, **t.SMALL))["id"]
        probe = t.read_bytes(t.scene_path("sky.hdr"))

        filler = fill_disk(data)
        for attempt, r in (("POST /jobs", c.post_json("/api/v1/jobs", dict(scene=scene, **t.SMALL))),
                           ("POST /probes", c.post("/api/v1/probes", probe, "application/octet-stream"))):
            assert r.status == 507, (attempt, r)
            error = r.json()["error"]
            assert error["code"] == "storage" and "refuses writes" in error["message"], (attempt, error)
            assert "No space left" in error["message"], error
        # Nothing half-made stays behind, and the job from before is all there is.
        assert os.listdir(os.path.join(data, "tmp")) == []
        assert os.listdir(os.path.join(data, "jobs")) == [kept]
        assert [j["id"] for j in c.get_json("/api/v1/jobs")["jobs"]] == [kept]
        assert c.job(kept)["state"] == "queued"

        os.unlink(filler)
        again = c.submit(dict(scene=scene, **t.SMALL))["id"]
        assert c.upload_probe(probe)["id"]
        assert sorted(os.listdir(os.path.join(data, "jobs"))) == sorted([kept, again])
        server.stop()


def test_writes_a_full_disk_refused_wait_for_room_then_land(start_server):
    """A job that runs on while the disk is full: its checkpoint and its final
    image stay in memory, the retries do not try them while there is no room
    (a try would fill the disk to the last byte again), and once there is
    room they land, every bit of them."""
    with data_on_a_small_tmpfs() as data:
        server = start_server(workers=1, data_dir=data)
        c = server.client
        spec = dict(scene=c.scene_id(), width=64, height=48, spp=1024, tile=16)
        job = c.submit(spec)["id"]
        c.wait_samples(job, 2)
        filler = fill_disk(data)
        st = c.wait_job(job, timeout=180)
        assert st["state"] == "done" and st["samples_done"] == 1024, st
        assert st["samples_saved"] < 1024, st
        # The checkpoint and the final image, both refused.
        f.wait_for("two refused writes kept", lambda: f.metric(c, "tessera_unwritten_files") == 2, 10, 0.1)
        assert f.metric(c, "tessera_unwritten_bytes") > 64 * 48 * 4 * 3
        # The first retry comes 5 s after the first refusal: there is still no room.
        f.wait_for("a retry that finds no room", lambda: retries(c, "no_room") >= 1, 30, 0.2)
        assert retries(c, "refused") == 0 and retries(c, "written") == 0

        os.unlink(filler)
        # The next retry comes 10 s after the first.
        assert c.wait_saved(job, 1024, timeout=40)["samples_saved"] == 1024
        f.wait_for("the final image written too", lambda: f.metric(c, "tessera_unwritten_files") == 0, 10, 0.1)
        assert retries(c, "written") == 2 and retries(c, "refused") == 0
        assert os.path.isfile(os.path.join(data, "jobs", job, "image.exr"))
        server.stop()
        again = start_server(workers=0, data_dir=data)
        st = again.client.job(job)
        assert st["state"] == "done" and st["samples_saved"] == 1024, st
        t.assert_same_bits(again.client.rgb(job), t.reference_for(spec, "cornell.glb"),
                           "checkpoint written once the full disk had room")
        again.stop()
