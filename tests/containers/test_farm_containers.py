"""docker/compose.yaml's farm in real containers (podman and podman-compose,
Redis built from Debian's redis-server): a job rendered through it has the
offline render's bits, two workers share a job, a worker killed mid-job
changes no bit, the farm stops cleanly in dependency order, and brought up
again it still has its jobs.

The images (tessera/server, tessera/worker, tessera/redis) must exist:
tests/containers/run.sh builds them, then runs this file. The tests run in
order on one farm; each says what it leaves for the next.
"""
import os
import secrets
import shutil
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(SOURCE, "tests", "e2e"))
import tessera_e2e as t  # noqa: E402  (the e2e client, offline references, EXR reader)
from tessera_farm import wait_for  # noqa: E402

COMPOSE = os.environ.get("TESSERA_PODMAN_COMPOSE", "podman-compose")
WORK = os.environ.get("TESSERA_CONTAINERS_WORK") or t.new_tmp_dir("containers")
PROJECT = "tessera-test"
UID_GID = "10001:10001"
LEASE = 30  # compose.yaml's --lease-seconds
SCENE, PROBE = "probe_scene.glb", "sky.hdr"


def run(argv, timeout=300, check=True):
    p = subprocess.run(argv, capture_output=True, timeout=timeout, stdin=subprocess.DEVNULL)
    if check and p.returncode != 0:
        raise AssertionError("%s exited %d:\n%s\n%s" % (" ".join(argv), p.returncode,
                                                         p.stdout.decode(errors="replace")[-4000:],
                                                         p.stderr.decode(errors="replace")[-4000:]))
    return p


class Farm:
    """The compose project: compose.yaml copied unchanged beside a fresh token."""

    def __init__(self, work):
        self.dir = os.path.join(work, "farm")
        shutil.rmtree(self.dir, ignore_errors=True)
        os.makedirs(self.dir)
        self.compose_file = os.path.join(self.dir, "compose.yaml")
        shutil.copyfile(os.path.join(SOURCE, "docker", "compose.yaml"), self.compose_file)
        self.token = secrets.token_urlsafe(24)
        token_file = os.path.join(self.dir, "tessera-token.txt")
        with open(token_file, "w") as fh:
            fh.write(self.token + "\n")
        os.chmod(token_file, 0o644)  # the containers' user reads it
        self.port = t.free_port()
        os.environ["TESSERA_PORT"] = str(self.port)
        self.client = t.Client("http://127.0.0.1:%d" % self.port, token=self.token)

    def compose(self, *args, timeout=300):
        return run([COMPOSE, "-p", PROJECT, "-f", self.compose_file] + list(args), timeout=timeout)

    def up(self, workers):
        # --no-build: run.sh built the images (with --format docker, which keeps HEALTHCHECK).
        self.compose("up", "-d", "--no-build", "--scale", "worker=%d" % workers)

    def containers(self, service, all=False):
        """Container names of a service, oldest first."""
        argv = ["podman", "ps", "--format", "{{.Names}}", "--sort", "created",
                "--filter", "label=com.docker.compose.project=" + PROJECT,
                "--filter", "label=com.docker.compose.service=" + service]
        return run(argv + (["-a"] if all else [])).stdout.decode().split()

    def state(self, name):
        out = run(["podman", "inspect", "--format", "{{.State.Status}} {{.State.ExitCode}}", name]).stdout.decode()
        status, code = out.split()
        return status, int(code)

    def wait_healthy(self):
        """The server's healthcheck, run by hand (podman's timer needs systemd),
        then the published port from this host."""
        (server,) = self.containers("server")
        wait_for("%s healthy" % server,
                 lambda: run(["podman", "healthcheck", "run", server], check=False).returncode == 0, 60, 0.5)
        wait_for("the API on port %d" % self.port, self.client.healthy, 30)

    def alive_workers(self, n):
        return wait_for("%d workers alive" % n,
                        lambda: (lambda ws: ws if len(ws) == n else None)(
                            [w for w in self.client.workers() if w["alive"]]), 60, 0.5)

    def logs(self):
        out = []
        for name in run(["podman", "ps", "-a", "--format", "{{.Names}}", "--filter",
                         "label=com.docker.compose.project=" + PROJECT]).stdout.decode().split():
            p = run(["podman", "logs", "--tail", "25", name], check=False)
            out.append("---- %s ----\n%s%s" % (name, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace")))
        return "\n".join(out)

    def volumes(self):
        return run(["podman", "volume", "ls", "--format", "{{.Name}}"]).stdout.decode().split()

    def remove(self):
        run([COMPOSE, "-p", PROJECT, "-f", self.compose_file, "down", "-t", "10"], check=False, timeout=300)
        for v in self.volumes():
            if v.startswith(PROJECT + "_"):
                run(["podman", "volume", "rm", "-f", v], check=False)


@pytest.fixture(scope="module")
def farm(request):
    f = Farm(WORK)
    f.remove()  # what an interrupted run left
    f.shared = {"volumes_before": set(f.volumes())}
    yield f
    if request.session.testsfailed:
        # run.sh prints it when a test failed.
        with open(os.path.join(f.dir, "logs.txt"), "w") as fh:
            fh.write(f.logs())
    f.remove()


def render_and_compare(farm, spec, what):
    job = farm.client.submit(spec)["id"]
    st = farm.client.wait_job(job, timeout=240)
    assert st["state"] == "done", "%s: %s" % (what, st)
    got = farm.client.rgb(job)
    t.assert_same_bits(got, t.reference_for(spec, SCENE, PROBE), what)
    return job


def test_the_server_image_has_no_render_libraries():
    """The server image carries tessera-server and tessera-validate, the
    upload validator built without Embree or OpenImageIO (OpenImageIO's
    Debian package brings OpenCV, ffmpeg and more): neither library, nor the
    worker, is in it. The worker image has them."""
    def libraries(image):
        return run(["podman", "run", "--rm", "--entrypoint", "sh", image, "-c", "ldconfig -p; ls /opt/tessera/bin"]
                   ).stdout.decode()
    server, worker = libraries("tessera/server"), libraries("tessera/worker")
    for lib in ("libembree", "libOpenImageIO", "libopencv", "libavcodec"):
        assert lib not in server, "the server image has %s" % lib
        assert lib in worker, "the worker image lacks %s" % lib
    assert "tessera-validate" in server and "tessera-worker" not in server, server
    assert "tessera-worker" in worker, worker


def test_compose_comes_up_with_a_token(farm):
    """Leaves: Redis, the server and one worker running."""
    farm.up(workers=1)
    farm.wait_healthy()
    assert farm.client.get("/api/v1/jobs", token="").status == 401  # every call needs the token
    w = farm.alive_workers(1)
    assert farm.client.get_json("/api/v1/workers")["queue"] == "redis", w
    # The image keeps its own HEALTHCHECK (built in docker format).
    hc = run(["podman", "image", "inspect", "--format", "{{json .HealthCheck}}", "tessera/server"]).stdout.decode()
    assert "/healthz" in hc, hc


def test_a_job_renders_the_offline_bits(farm):
    """Through the containers: upload (validated in the server image), tiles
    on Redis, assets fetched by the worker. Leaves: the job, for the restart."""
    farm.shared["scene"] = farm.client.upload_scene(t.read_bytes(t.scene_path(SCENE)))["id"]
    farm.shared["probe"] = farm.client.upload_probe(t.read_bytes(t.scene_path(PROBE)))["id"]
    # Refused in the server image too, by its validator: a PFM cut short.
    pfm = b"PF\n2 1\n-1.0\n" + b"\x00\x00\x80\x3f" * 6
    r = farm.client.post("/api/v1/probes", pfm[:-5], "application/octet-stream")
    assert r.status == 422, (r.status, r.body)
    spec = {"scene": farm.shared["scene"], "probe": farm.shared["probe"], "width": 64, "height": 48, "spp": 32,
            "tile": 16}
    job = render_and_compare(farm, spec, "one worker")
    farm.shared["first"] = (job, farm.client.exr_bytes(job))
    # The volume's files belong to the images' one uid and gid.
    (server,) = farm.containers("server")
    owners = run(["podman", "exec", server, "sh", "-c", "stat -c %u:%g /data $(find /data -mindepth 1 | head -50)"]
                 ).stdout.decode().split()
    assert owners and set(owners) == {UID_GID}, owners


def test_two_workers_both_take_tasks(farm):
    """Scaled to 2. Leaves: two workers running."""
    farm.up(workers=2)
    before = {w["id"]: w["tasks_done"] for w in farm.alive_workers(2)}
    # Long enough (10 s or so) that a worker still starting up gets its share.
    spec = {"scene": farm.shared["scene"], "probe": farm.shared["probe"], "width": 256, "height": 192,
            "spp": 128, "tile": 32}
    render_and_compare(farm, spec, "two workers")
    after = {w["id"]: w["tasks_done"] for w in farm.client.workers() if w["alive"]}
    took = {i: after.get(i, 0) - n for i, n in before.items()}
    assert len(took) == 2 and all(n > 0 for n in took.values()), "tasks done per worker: %s" % took


def test_a_worker_killed_mid_job_changes_no_bit(farm):
    """SIGKILL to one worker's container while it holds tasks; its tasks are
    taken over after the lease. Leaves: two workers running again."""
    spec = {"scene": farm.shared["scene"], "probe": farm.shared["probe"], "width": 256, "height": 192,
            "spp": 256, "tile": 32}
    job = farm.client.submit(spec)["id"]
    victim = farm.containers("worker")[-1]
    host = run(["podman", "inspect", "--format", "{{.Config.Hostname}}", victim]).stdout.decode().strip()

    def victim_holds_tasks():
        st = farm.client.job(job)
        assert st["state"] in ("queued", "running"), "the job ended before a worker was killed: %s" % st
        return any(w["host"] == host and w["tasks_held"] > 0 and w["tasks_done"] > 0 for w in farm.client.workers())

    wait_for("worker %s holding tasks of job %s" % (victim, job), victim_holds_tasks, 60, 0.1)
    run(["podman", "kill", victim])
    assert farm.client.job(job)["state"] in ("queued", "running")
    st = farm.client.wait_job(job, timeout=LEASE + 180)
    assert st["state"] == "done", st
    t.assert_same_bits(farm.client.rgb(job), t.reference_for(spec, SCENE, PROBE), "a worker killed")
    # Its restart policy may have started it again; if not, start it for the clean stop.
    if farm.state(victim)[0] != "running":
        run(["podman", "start", victim])
    farm.alive_workers(2)


def test_stops_cleanly_in_dependency_order(farm):
    """Workers (each finishes what it holds), then the server, then Redis:
    every one exits 0, with a job halfway. `down` then leaves no volume but
    the two named ones. Leaves: the halfway job, for the restart."""
    spec = {"scene": farm.shared["scene"], "probe": farm.shared["probe"], "width": 256, "height": 192,
            "spp": 512, "tile": 32}
    job = farm.client.submit(spec)["id"]
    wait_for("job %s under way" % job, lambda: farm.client.job(job)["tiles_done"] > 0, 60, 0.1)
    farm.shared["interrupted"] = (job, spec)
    for service in ("worker", "server", "redis"):
        names = farm.containers(service)
        assert names, "no %s running" % service
        run(["podman", "stop", "-t", "60"] + names, timeout=120)
        for n in names:
            assert farm.state(n) == ("exited", 0), "%s: %s" % (n, farm.state(n))
    farm.compose("down")
    left = set(farm.volumes()) - farm.shared["volumes_before"]
    assert left == {PROJECT + "_redis-data", PROJECT + "_server-data"}, "volumes left by down: %s" % sorted(left)


def test_up_again_finds_its_jobs(farm):
    farm.up(workers=1)
    farm.wait_healthy()
    job, exr = farm.shared["first"]
    assert farm.client.job(job)["state"] == "done"
    assert farm.client.exr_bytes(job) == exr
    # The job stopped halfway by the stop goes on from where it was, to the offline bits.
    halfway, spec = farm.shared["interrupted"]
    assert farm.client.job(halfway)["state"] in ("queued", "running"), farm.client.job(halfway)
    st = farm.client.wait_job(halfway, timeout=LEASE + 180)
    assert st["state"] == "done", st
    t.assert_same_bits(farm.client.rgb(halfway), t.reference_for(spec, SCENE, PROBE), "resumed after down and up")
    # And the farm still renders (Redis's streams are made again).
    spec = {"scene": farm.shared["scene"], "probe": farm.shared["probe"], "width": 32, "height": 24, "spp": 16,
            "tile": 16}
    render_and_compare(farm, spec, "after a restart")
