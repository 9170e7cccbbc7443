"""Farm mode (CONTRACT "Binaries", "Guarantees"): a real redis-server, a
tessera-server with --queue redis://... --workers 0, and separate
`tessera-worker --server URL --queue redis://...` processes, all on loopback.

Whatever happens to the workers, to Redis or to the server, a job's final EXR
has the bits of the offline render (`tessera-worker render`, same settings).
"""
import os
import shutil
import signal
import socket
import subprocess
import time

import pytest

import tessera_e2e as t
import tessera_farm as f

LEASE = 2  # seconds, on the server and on the workers


class Farm:
    """Redis + servers + farm workers of one test, all stopped after it."""

    def __init__(self, name):
        self.dir = t.new_tmp_dir("farm-" + name)
        self.redis = f.Redis(os.path.join(self.dir, "redis"))
        self.servers = []
        self.workers = []
        self.extra = []

    def start_server(self, lease=LEASE, workers=0, data_dir=None, port=None, extra_args=(), token=None):
        args = ["--queue", self.redis.url, "--lease-seconds", str(lease)] + list(extra_args)
        s = t.Server(workers=workers, data_dir=data_dir or os.path.join(self.dir, "data"), extra_args=args,
                     port=port, token=token)
        self.servers.append(s)
        s.start()
        return s

    def add_worker(self, server, lease=LEASE, cache=None, worker_id=None, server_url=None, **kw):
        wid = worker_id or "w%d" % (len(self.workers) + 1)
        w = f.FarmWorker(wid, server_url or server.url, self.redis.url,
                         cache or os.path.join(self.dir, "cache-" + wid), lease=lease, log_dir=self.dir, **kw)
        self.workers.append(w)
        return w.start()

    def wait_workers(self, client, ids, timeout=15.0):
        """Waits until GET /api/v1/workers lists all of `ids` as alive; returns them by id."""
        def seen():
            ws = {w["id"]: w for w in client.workers() if w["alive"]}
            return ws if all(i in ws for i in ids) else None
        return f.wait_for("workers %s in GET /api/v1/workers" % list(ids), seen, timeout, 0.05)

    def close(self, passed):
        for w in self.workers:
            w.stop(timeout=5)
        for s in self.servers:
            s.stop()
        self.redis.stop()
        for x in self.extra:
            x.close()
        if not passed:
            for s in self.servers:
                print("---- tessera-server log (%s) ----\n%s" % (s.data_dir, s.log()[-6000:]))
            for w in self.workers:
                print("---- worker %s log ----\n%s" % (w.id, w.log()))
            print("---- redis log ----\n" + self.redis.log())
        else:
            shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture
def farm(request):
    assert os.access(f.REDIS_SERVER, os.X_OK), "no redis-server (docker/debian-packages.txt lists it; make test installs it)"
    fm = Farm(request.node.name[:60])
    fm.redis.start()
    yield fm
    passed = getattr(request.node, "rep_call", None) is not None and request.node.rep_call.passed
    fm.close(passed)


def long_job_on_workers(farm, count, samples=2):
    """A server and `count` farm workers running a FARM_LONG job that has
    `samples` spp done: (client, workers, spec, job id)."""
    s = farm.start_server()
    c = s.client
    workers = [farm.add_worker(s) for _ in range(count)]
    farm.wait_workers(c, [w.id for w in workers])
    spec = dict(scene=c.scene_id(), **f.FARM_LONG)
    job = c.submit(spec)["id"]
    c.wait_samples(job, samples)
    return c, workers, spec, job


def held_task(farm, workers, timeout=30.0):
    """Stops (SIGSTOP) a worker that holds a task entry, and returns (entry, worker,
    seconds since it last renewed the entry) once that entry has stayed
    unacknowledged under it with no result for it posted: it really was holding it."""
    by_id = {w.id: w for w in workers}
    deadline = time.time() + timeout
    while time.time() < deadline:
        # A fresh look each time: entries of tiny early tasks are gone in milliseconds.
        held = [(e, by_id[c]) for e, c in farm.redis.pending().items() if c in by_id and by_id[c].alive()]
        if not held:
            time.sleep(0.01)
            continue
        entry, w = held[-1]  # the newest: the likeliest to be still rendering
        w.signal(signal.SIGSTOP)
        time.sleep(0.3)
        idle = farm.redis.held(entry, w.id)
        if idle is not None:
            return entry, w, idle
        w.signal(signal.SIGCONT)
    raise AssertionError("no worker held a task for %.0f s: %s" % (timeout, farm.redis.pending()))


def wait_reclaimed(farm, entry, victim, since):
    """Waits until another worker owns `entry` (or it is done); returns the seconds since `since`."""
    def moved():
        owner = farm.redis.pending().get(entry)
        return owner != victim.id
    f.wait_for("entry %s to be taken over from %s" % (entry, victim.id), moved, 4 * LEASE + 10, 0.02)
    return time.time() - since


def finish_same_bits(client, job, spec, what, timeout=120):
    st = client.wait_job(job, timeout=timeout)
    assert st["state"] == "done" and st["samples_done"] == spec["spp"], st
    t.assert_same_bits(client.rgb(job), t.reference_for(spec, "cornell.glb"), what)
    return st


# ---------------------------------------------------------------- tests


def test_one_and_three_workers_match_offline_and_streams_are_trimmed(farm):
    s = farm.start_server()
    c = s.client
    spec = dict(scene=c.scene_id(), **f.FARM_SHORT)
    reference = t.reference_for(spec, "cornell.glb")

    farm.add_worker(s)
    farm.wait_workers(c, ["w1"])
    one = c.submit(spec)["id"]
    finish_same_bits(c, one, spec, "1 farm worker vs offline")
    farm.redis.assert_streams_empty()

    farm.add_worker(s)
    farm.add_worker(s)
    before = {w["id"]: w["tasks_done"] for w in farm.wait_workers(c, ["w1", "w2", "w3"]).values()}
    three = c.submit(spec)["id"]
    assert three != one
    finish_same_bits(c, three, spec, "3 farm workers vs offline")
    t.assert_same_bits(c.rgb(three), c.rgb(one), "3 workers vs 1 worker")
    t.assert_same_bits(c.rgb(one), reference, "1 worker vs offline")
    # Acknowledged entries leave Redis: nothing stays in either stream or pending.
    farm.redis.assert_streams_empty()
    assert farm.redis.pending() == {}
    assert farm.redis.command("XPENDING", f.RESULTS, f.RESULT_GROUP)[0] == 0
    # All three took part (24 tiles x 9 passes), as the heartbeats tell.
    def all_worked():
        ws = {w["id"]: w for w in c.workers()}
        return all(ws.get(i, {}).get("tasks_done", 0) > before[i] for i in before) and ws
    f.wait_for("every worker to report tasks done", all_worked, 5, 0.1)


def test_a_target_error_job_on_two_workers_matches_offline(farm):
    """Issue 15: a job that stops each tile at a target error, rendered by two
    farm workers over Redis, ends with the offline render's bits: its
    decisions are made from the film alone, whoever rendered which tile."""
    s = farm.start_server()
    c = s.client
    workers = [farm.add_worker(s) for _ in range(2)]
    farm.wait_workers(c, [w.id for w in workers])
    before = {w["id"]: w["tasks_done"] for w in c.workers()}
    spec = dict(scene=c.scene_id(), width=48, height=32, spp=256, tile=16, target_error=3e-3)
    job = c.submit(spec)["id"]
    st = c.wait_job(job, timeout=180)
    assert st["state"] == "done" and st["stop_reason"] == "target_error", st
    assert st["samples_mean"] < spec["spp"], st
    t.assert_same_bits(c.rgb(job), t.reference_for(spec, "cornell.glb"), "target-error job on 2 farm workers vs offline")
    # Both took part, as their heartbeats tell (a moment after the job ends).
    def both_worked():
        ws = {w["id"]: w for w in c.workers()}
        return all(ws.get(w.id, {}).get("tasks_done", 0) > before.get(w.id, 0) for w in workers) and ws
    f.wait_for("both workers to report tasks done", both_worked, 5, 0.1)
    farm.redis.assert_streams_empty()


def test_workers_listed_with_queue_redis(farm):
    s = farm.start_server()
    c = s.client
    w1 = farm.add_worker(s)
    w2 = farm.add_worker(s)
    listed = farm.wait_workers(c, ["w1", "w2"])
    body = c.get_json("/api/v1/workers")
    assert body["queue"] == "redis", body
    for w in (w1, w2):
        got = listed[w.id]
        assert got["pid"] == w.pid and got["threads"] == 1 and got["alive"], got
        assert got["host"] == socket.gethostname(), got
        assert got["busy_task"] == "" and got["tasks_held"] == 0, got
    # A worker that exits (SIGTERM) leaves the list; a heartbeat key is gone with it.
    w2.stop()
    f.wait_for("w2 to leave GET /api/v1/workers", lambda: "w2" not in {x["id"] for x in c.workers()}, 5)
    assert farm.redis.command("EXISTS", "tessera:worker:w2") == 0
    assert farm.redis.command("EXISTS", "tessera:worker:w1") == 1
    assert 0 < farm.redis.command("TTL", "tessera:worker:w1") <= max(3, LEASE)


def test_server_local_workers_join_the_farm(farm):
    """--workers N with --queue redis: N local farm workers, listed under queue "redis"."""
    s = farm.start_server(workers=2)
    c = s.client
    ws = f.wait_for("2 local farm workers", lambda: len([w for w in c.workers() if w["alive"]]) >= 2 and c.workers(),
                    15, 0.05)
    assert c.get_json("/api/v1/workers")["queue"] == "redis"
    assert len({w["pid"] for w in ws}) == 2 and all(w["pid"] != s.proc.pid for w in ws), ws
    s.known_worker_pids.update(w["pid"] for w in ws)
    spec = dict(scene=c.scene_id(), **f.FARM_SHORT)
    finish_same_bits(c, c.submit(spec)["id"], spec, "2 local farm workers vs offline")
    farm.redis.assert_streams_empty()


def test_worker_kill9_its_task_is_reclaimed_after_the_lease(farm):
    c, workers, spec, job = long_job_on_workers(farm, 3)

    entry, victim, idle = held_task(farm, workers)
    killed_at = time.time()
    victim.kill()  # SIGKILL while it holds the entry
    assert c.job(job)["state"] == "running"
    took = wait_reclaimed(farm, entry, victim, killed_at)
    # Taken over only once a whole lease has passed since the victim's last renewal.
    assert idle + took >= LEASE - 0.1, "entry %s taken over %.2f s after its last renewal, before the lease" % (
        entry, idle + took)
    finish_same_bits(c, job, spec, "job with a SIGKILLed farm worker vs offline")
    farm.redis.assert_streams_empty()
    assert c.job(job)["state"] == "done"


def test_worker_sigstop_past_the_lease_duplicate_dropped(farm):
    c, workers, spec, job = long_job_on_workers(farm, 3)

    entry, victim, idle = held_task(farm, workers)  # SIGSTOPped, holding `entry`
    stopped_at = time.time()
    try:
        took = wait_reclaimed(farm, entry, victim, stopped_at)
        assert idle + took >= LEASE - 0.1, "entry %s taken over %.2f s after its last renewal, before the lease" % (
            entry, idle + took)
        running = c.job(job)
        assert running["state"] == "running", "the job must outlast the lease: %s" % running
    finally:
        victim.signal(signal.SIGCONT)
    # The continued worker finishes its copy of the task: one of the two results is a duplicate.
    finish_same_bits(c, job, spec, "job with a SIGSTOPped/SIGCONTed farm worker vs offline")
    # Its copy may still be rendering when the job finishes: wait for it to land (and be dropped).
    def duplicate_counted():
        st = c.job(job)
        dropped = f.metric(c, "tessera_duplicate_results_total") or 0
        return (st.get("duplicates_dropped", 0) >= 1 or dropped >= 1) and (st, dropped)
    st, dropped = f.wait_for("the late result of %s to be dropped as a duplicate" % victim.id, duplicate_counted, 30, 0.1)
    assert st["state"] == "done"
    assert victim.alive()
    farm.redis.assert_streams_empty()


def test_a_task_that_loses_three_workers_fails_its_job(farm):
    """A task whose renders keep dying (a scene that crashes the renderer,
    played here by SIGKILLing whoever renders it) must not go round the farm
    for ever: the third worker lost on it fails the job with a clear message,
    and the farm stays usable. One worker at a time, each started once the
    previous one's lease has run out, so it takes that task over first."""
    s = farm.start_server()
    c = s.client
    # One tile: from 8192 spp on, each task is seconds of rendering.
    spec = dict(scene=c.scene_id(), width=32, height=32, spp=65536, tile=32)
    worker = farm.add_worker(s)
    farm.wait_workers(c, [worker.id])
    job = c.submit(spec)["id"]
    c.wait_samples(job, 8192, timeout=120)

    def rendering(w, task=None):
        def check():
            st = next((x for x in c.workers() if x["id"] == w.id and x["alive"]), None)
            return st and st["busy_task"] and (task is None or st["busy_task"] == task) and st["busy_task"]
        return check
    def long_task():
        # Heartbeats are a second apart: a busy task reported twice running, and not
        # yet part of the job's progress, is one the worker really is rendering.
        first = rendering(worker)()
        time.sleep(1.2)
        again = rendering(worker)()
        return first and first == again and int(first.split("/")[1]) >= c.job(job)["passes_done"] and first
    task = f.wait_for("%s rendering a long task" % worker.id, long_task, 60, 0.05)
    for k in range(3):
        worker.kill()
        time.sleep(LEASE + 0.5)  # its tasks are anybody's now; the oldest is `task`
        worker = farm.add_worker(s)
        if k < 2:
            f.wait_for("%s rendering %s after kill %d" % (worker.id, task, k + 1), rendering(worker, task), 30, 0.05)
    st = f.wait_for("the job to fail", lambda: (j := c.job(job))["state"] in ("failed", "done") and j, 60, 0.1)
    assert st["state"] == "failed", st
    pass_index, tile = task.split("/")[1], task.split("/")[2]
    assert "tile %s of pass %s was lost by 3 workers" % (tile, pass_index) in st["error"], st["error"]
    # The fourth worker is free for the next job.
    small = dict(scene=spec["scene"], **f.FARM_SHORT)
    finish_same_bits(c, c.submit(small)["id"], small, "job after a failed one", timeout=120)


def test_redis_sigkill_and_restart_mid_job(farm):
    farm.redis.stop()
    farm.redis.fsync = "always"  # every write on disk before Redis answers
    farm.redis.start()
    assert farm.redis.command("CONFIG", "GET", "appendfsync") == [b"appendfsync", b"always"]
    assert farm.redis.command("CONFIG", "GET", "appendonly") == [b"appendonly", b"yes"]
    s = farm.start_server()
    c = s.client
    workers = [farm.add_worker(s) for _ in range(2)]
    farm.wait_workers(c, [w.id for w in workers])
    spec = dict(scene=c.scene_id(), **f.FARM_LONG)
    job = c.submit(spec)["id"]
    before = c.wait_samples(job, 16)
    farm.redis.kill()
    assert os.path.isdir(os.path.join(farm.redis.dir, "appendonlydir")), os.listdir(farm.redis.dir)
    time.sleep(0.5)
    farm.redis.start()  # same port, same --dir: it reloads its AOF
    assert c.job(job)["state"] == "running"
    # The server sees a new Redis run_id and sends the work in flight again.
    f.wait_for("the server to notice the Redis restart", lambda: "resending work in flight" in s.log(), 10, 0.1)
    st = finish_same_bits(c, job, spec, "job across a Redis SIGKILL/restart vs offline")
    assert st["samples_done"] > before["samples_done"]
    farm.redis.assert_streams_empty()
    # The farm keeps working afterwards.
    assert all(w.alive() for w in workers)
    small = dict(scene=spec["scene"], **f.FARM_SHORT)
    finish_same_bits(c, c.submit(small)["id"], small, "job after the Redis restart")


def test_a_redis_restart_resets_the_streams_once(farm):
    # Recreating the streams deletes the one the result reader is blocked on,
    # and Redis answers that read with an error: the server once took that for
    # another loss and reset again, twice a second, for ever.
    s = farm.start_server()
    c = s.client
    workers = [farm.add_worker(s)]
    farm.wait_workers(c, [w.id for w in workers])
    farm.redis.kill()
    time.sleep(0.5)
    farm.redis.start()
    f.wait_for("the server to notice the Redis restart", lambda: "resending work in flight" in s.log(), 10, 0.1)
    time.sleep(4)  # eight of the monitor's rounds
    assert s.log().count("resending work in flight") == 1, s.log()[-2000:]
    dels = [l for l in farm.redis.cli("INFO", "commandstats").splitlines() if l.startswith("cmdstat_del:")]
    assert dels and dels[0].startswith("cmdstat_del:calls=1,"), dels
    spec = dict(scene=c.scene_id(), **f.FARM_SHORT)
    finish_same_bits(c, c.submit(spec)["id"], spec, "job after the Redis restart")


def test_the_api_answers_and_sigterm_stops_while_redis_is_unreachable(farm):
    farm.redis.stop()
    s = farm.start_server()  # its start waits for /healthz: the API answers without Redis
    c = s.client
    spec = dict(scene=c.scene_id(), **f.FARM_SHORT)
    job = c.submit(spec)["id"]
    time.sleep(1)
    assert c.job(job)["state"] == "queued"
    farm.redis.start()
    w = farm.add_worker(s)
    farm.wait_workers(c, [w.id])
    finish_same_bits(c, job, spec, "job submitted while Redis was down")
    farm.redis.stop()
    t0 = time.time()
    s.proc.send_signal(signal.SIGTERM)
    assert s.proc.wait(timeout=10) == 0
    assert time.time() - t0 < 10


def test_server_kill9_and_restart_mid_job(farm):
    first = farm.start_server()
    c = first.client
    workers = [farm.add_worker(first) for _ in range(2)]
    farm.wait_workers(c, [w.id for w in workers])
    spec = dict(scene=c.scene_id(), **f.FARM_LONG)
    job = c.submit(spec)["id"]
    c.wait_samples(job, 16)
    before = c.wait_saved(job, 16)
    first.kill()
    assert before["state"] == "running" and before["samples_done"] < spec["spp"], before

    # Same --data, same Redis, same port (the workers know the server by its URL).
    second = farm.start_server(data_dir=first.data_dir, port=first.port)
    c = second.client
    resumed = c.job(job)
    assert resumed["state"] in ("queued", "running"), resumed
    assert resumed["samples_done"] >= before["samples_saved"], (resumed, before)
    finish_same_bits(c, job, spec, "job across a server SIGKILL/restart vs offline")
    farm.redis.assert_streams_empty()
    assert all(w.alive() for w in workers)


def test_worker_downloads_each_asset_once_while_cached(farm):
    """Seen from outside: the worker reaches the server through a counting
    proxy, so every download is a GET there. Two jobs on a scene, a job with a
    probe, then a new worker process on the same --cache: each asset is
    downloaded once, and its cached folder is never written again."""
    s = farm.start_server()
    c = s.client
    proxy = f.CountingProxy(s.url)
    farm.extra.append(proxy)
    cache = os.path.join(farm.dir, "cache-assets")
    w = farm.add_worker(s, cache=cache, server_url=proxy.url)
    farm.wait_workers(c, [w.id])

    scene = c.scene_id()
    probe_scene = c.scene_id("probe_scene.glb")
    probe = c.upload_probe(t.read_bytes(t.scene_path("sky.hdr")))["id"]
    small = dict(scene=scene, width=32, height=24, spp=16, tile=16)
    lit = dict(scene=probe_scene, probe=probe, width=32, height=16, spp=8, tile=16)

    def run_jobs(what):
        for _ in range(2):
            finish_same_bits(c, c.submit(small)["id"], small, "cornell job " + what)
        st = c.wait_job(c.submit(lit)["id"])
        assert st["state"] == "done", st
        t.assert_same_bits(c.rgb(st["id"]), t.reference_for(lit, "probe_scene.glb", "sky.hdr"), "probe job " + what)

    run_jobs("through the counting proxy")
    folders = {"scene-" + scene, "scene-" + probe_scene, "probe-" + probe}
    assert set(os.listdir(cache)) == folders, os.listdir(cache)
    stamps = {}
    for folder in folders:
        d = os.path.join(cache, folder)
        names = sorted(os.listdir(d))
        assert ".complete" in names and len(names) >= 2, (folder, names)
        with open(os.path.join(d, "test-marker"), "w") as out:  # gone if the folder were written again
            out.write("x")
        for n in names:
            st = os.stat(os.path.join(d, n))
            stamps[(folder, n)] = (st.st_ino, st.st_mtime_ns if n != ".complete" else 0)  # .complete: touched on use

    # A new worker process on the same cache finds everything there.
    w.stop()
    w.start()
    farm.wait_workers(c, [w.id])
    run_jobs("of a restarted worker")

    gets = {p: n for p, n in proxy.counts.items() if p.startswith(("/api/v1/scenes/", "/api/v1/probes/"))}
    assert "/api/v1/probes/%s/data" % probe in gets, gets
    assert len([p for p in gets if "/files/" in p]) == 2, gets
    assert all(n == 1 for n in gets.values()), "the worker downloaded a cached asset again: %s" % gets
    for folder in folders:
        assert os.path.exists(os.path.join(cache, folder, "test-marker")), "%s was written again" % folder
    for (folder, n), stamp in stamps.items():
        st = os.stat(os.path.join(cache, folder, n))
        assert (st.st_ino, st.st_mtime_ns if n != ".complete" else 0) == stamp, (folder, n)
    assert not [n for n in os.listdir(cache) if ".part." in n]


def test_a_cached_file_changed_on_disk_is_downloaded_again(farm):
    # A worker trusted its cache entry once it was complete: an edited file
    # (here the red wall's colour, same length) rendered wrong pixels in a
    # job marked done. Each process now checks an entry against its id first.
    import glob
    s = farm.start_server()
    c = s.client
    cache = os.path.join(farm.dir, "cache-shared")
    w = farm.add_worker(s, cache=cache)
    farm.wait_workers(c, [w.id])
    spec = dict(scene=c.scene_id(), **f.FARM_SHORT)
    finish_same_bits(c, c.submit(spec)["id"], spec, "before the cache was changed")
    w.stop()
    cached = [p for p in glob.glob(cache + "/scene-*/*") if not p.endswith(".complete")]
    assert len(cached) == 1, cached
    data = t.read_bytes(cached[0])
    assert data.count(b"[0.63, 0.065") == 1, "cornell.glb's red wall colour moved: update this test"
    with open(cached[0], "wb") as out:
        out.write(data.replace(b"[0.63, 0.065", b"[0.13, 0.865"))
    w.start()
    farm.wait_workers(c, [w.id])
    again = dict(spec, seed=7)
    finish_same_bits(c, c.submit(again)["id"], again, "after the cached scene was changed")
    assert "does not match its id; downloading it again" in w.log(), w.log()
    assert t.read_bytes(cached[0]) == data, "the entry was not replaced by a good copy"


def test_a_second_server_on_the_same_redis_waits_for_the_first(farm):
    # It used to delete the first server's streams and read its results:
    # both hung. Now it waits for the first one's claim on the Redis to lapse.
    a = farm.start_server()
    workers = [farm.add_worker(a) for _ in range(2)]
    farm.wait_workers(a.client, [w.id for w in workers])
    spec = dict(scene=a.client.scene_id(), **f.FARM_LONG)
    job_a = a.client.submit(spec)["id"]
    a.client.wait_samples(job_a, 2)
    b = farm.start_server(data_dir=os.path.join(farm.dir, "data-b"))
    small = dict(scene=b.client.scene_id(), **f.FARM_SHORT)
    job_b = b.client.submit(small)["id"]
    f.wait_for("the second server to say why it waits", lambda: "another server" in b.log(), 10, 0.1)
    assert a.data_dir in b.log(), b.log()[-1000:]
    finish_same_bits(a.client, job_a, spec, "the first server's job while a second one waits")
    assert b.client.job(job_b)["state"] == "queued"
    a.stop()  # a clean stop hands the Redis over at once
    finish_same_bits(b.client, job_b, small, "the second server's job once the first stopped")
    farm.redis.assert_streams_empty()


def test_a_server_paused_past_its_claim_takes_it_back_quietly(farm):
    s = farm.start_server()
    c = s.client
    w = farm.add_worker(s)
    farm.wait_workers(c, [w.id])
    s.proc.send_signal(signal.SIGSTOP)
    time.sleep(4)  # its claim on the Redis lapses after 3 s
    s.proc.send_signal(signal.SIGCONT)
    time.sleep(1.5)
    assert "another server" not in s.log() and "resending work in flight" not in s.log(), s.log()[-1500:]
    spec = dict(scene=c.scene_id(), **f.FARM_SHORT)
    finish_same_bits(c, c.submit(spec)["id"], spec, "job after the server was paused")


def test_a_worker_whose_token_the_server_refuses_stops_at_start(farm):
    # It used to join the farm and fail every job it touched (its asset
    # downloads answered 401): now it asks the server once and stops, exit 3.
    s = farm.start_server(token="the-right-token-0123456789")
    bad = os.path.join(farm.dir, "bad-token")
    with open(bad, "w") as out:
        out.write("a-wrong-token-0123456789\n")
    w = farm.add_worker(s, token_file=bad)
    assert w.proc.wait(timeout=20) == 3, w.log()
    assert "refuses this worker's token" in w.log(), w.log()
    good = os.path.join(farm.dir, "good-token")
    with open(good, "w") as out:
        out.write("the-right-token-0123456789\n")
    ok = farm.add_worker(s, token_file=good)
    farm.wait_workers(s.client, [ok.id])
    spec = dict(scene=s.client.scene_id(), **f.FARM_SHORT)
    finish_same_bits(s.client, s.client.submit(spec)["id"], spec, "job on the worker with the right token")


def cpu_seconds(pid):
    with open("/proc/%d/stat" % pid) as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_cancel_reaches_farm_workers_quickly(farm):
    """With the default lease (30 s, as docker/compose.yaml uses) and tasks
    of several seconds: a cancel stops the workers within a couple of
    seconds, not at the end of their tasks or of a lease."""
    s = farm.start_server(lease=30)
    c = s.client
    workers = [farm.add_worker(s, lease=None) for _ in range(3)]
    farm.wait_workers(c, [w.id for w in workers])
    spec = dict(scene=c.scene_id(), width=96, height=32, spp=65536, tile=32)
    job = c.submit(spec)["id"]
    c.wait_samples(job, 2048, timeout=60)  # 3 tiles; a task of the next pass takes ~4 s of CPU

    def all_busy():
        ws = [w for w in c.workers() if w["alive"]]
        return len(ws) == 3 and all(w["busy_task"] for w in ws)
    f.wait_for("all 3 workers busy", all_busy, 20, 0.05)
    canceled_at = time.time()
    r = c.delete("/api/v1/jobs/" + job)
    assert r.status in (200, 202, 204), r
    assert c.job(job)["state"] == "canceled"

    def idle():
        ws = [w for w in c.workers() if w["alive"]]
        return len(ws) == 3 and not any(w["busy_task"] for w in ws)
    f.wait_for("all workers idle (busy_task empty) after the cancel", idle, 3.0, 0.05)
    # And they really stopped rendering: (almost) no CPU time from now on.
    cpu = {w.id: cpu_seconds(w.pid) for w in workers}
    time.sleep(0.5)
    used = {w.id: cpu_seconds(w.pid) - cpu[w.id] for w in workers}
    assert all(u < 0.15 for u in used.values()), "workers still render after the cancel: %s CPU s" % used
    assert time.time() - canceled_at < 4.0
    samples = c.job(job)["samples_done"]
    farm.redis.assert_streams_empty()
    assert farm.redis.pending() == {}
    # The farm is free for the next job right away.
    small = dict(scene=spec["scene"], **f.FARM_SHORT)
    finish_same_bits(c, c.submit(small)["id"], small, "job after a cancel", timeout=60)
    assert c.job(job)["state"] == "canceled" and c.job(job)["samples_done"] == samples


def test_a_worker_given_only_the_server_joins_its_queue(farm):
    """CONTRACT "Binaries": `tessera-worker --server URL [--queue ...]`.
    Without --queue a worker asks the server which queue it runs, and joins it."""
    s = farm.start_server()
    c = s.client
    assert c.get_json("/api/v1/workers")["queue_url"] == farm.redis.url
    # With a trailing slash, as a URL is often pasted: the worker drops it.
    w = f.FarmWorker("w-server-only", s.url + "/", None, os.path.join(farm.dir, "cache-server-only"), log_dir=farm.dir)
    farm.workers.append(w)
    w.start()
    farm.wait_workers(c, [w.id])
    spec = dict(scene=c.scene_id(), **t.SMALL)
    job = c.submit(spec)["id"]
    assert c.wait_job(job)["state"] == "done"
    t.assert_same_bits(c.rgb(job), t.reference_for(spec, "cornell.glb"), "job on a worker that asked for the queue")
    assert "joining the server's queue " + farm.redis.url in w.log()


@pytest.mark.parametrize("args, says", [
    (["--server", "http://127.0.0.1:9/api/v1"], "a path"),
    (["--server", "http://::1:8080"], "brackets"),
    (["--server", "https://127.0.0.1:8443"], "TLS"),
    (["--server", "http://127.0.0.1:9", "--lease-seconds", "0"], "--lease-seconds must be > 0"),
    (["--server", "http://127.0.0.1:9", "--threads", "-1"], "--threads"),
])
def test_a_bad_server_url_or_flag_exits_2_at_once_without_asking_the_server(args, says):
    """No server listens on port 9: every flag is checked before the worker
    waits for the server to say which queue it runs (30 s)."""
    r = subprocess.run([t.WORKER_BIN] + args, capture_output=True, timeout=60)
    err = r.stderr.decode()
    assert r.returncode == 2, (r.returncode, err)  # 3 once it had given up on the server
    assert says in err, err
    assert "waiting for the server" not in err, err


def test_a_worker_given_only_an_embedded_server_says_why_it_cannot_join(start_server):
    s = start_server(workers=0)
    assert "queue_url" not in s.client.get_json("/api/v1/workers")
    cache = t.new_tmp_dir("cache-embedded")
    r = subprocess.run([t.WORKER_BIN, "--server", s.url, "--cache", cache], capture_output=True, timeout=60)
    err = r.stderr.decode()
    assert r.returncode == 3, (r.returncode, err)
    assert "embedded queue" in err and "--queue redis://" in err, err
    shutil.rmtree(cache, ignore_errors=True)
