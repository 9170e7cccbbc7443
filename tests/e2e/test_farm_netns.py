"""The farm on several hosts: Redis, the server and two workers each in a
network namespace of their own, joined by veth pairs on a bridge that lives
in a namespace too (the test's own 10.77.N.0/24; the only interface in the
root namespace is the test's veth into that bridge, so the test can talk to
the server). One worker's link is cut mid-job and restored: the job still
ends with the bits of the offline render. And a worker given only the
server's URL finds Redis that the server names by a loopback address.

Needs root (ip netns); skips with a message otherwise. The namespaces are
removed whatever happens.
"""
import os
import re
import shutil
import subprocess
import time

import pytest

import tessera_e2e as t
import tessera_farm as f

LEASE = 2
TOKEN = "netns-farm-test-token-0123456789abcdef"
NS_PATTERN = re.compile(r"^tsf(\d+)-")


def ip(*args, check=True):
    p = subprocess.run(["ip"] + list(args), capture_output=True, timeout=30)
    if check and p.returncode != 0:
        raise RuntimeError("ip %s: %s" % (" ".join(args), p.stderr.decode(errors="replace").strip()))
    return p


def skip(why):
    print("SKIPPED test_farm_netns: " + why)
    pytest.skip(why)


def remove_stale():
    """Namespaces left by a run of this test that was killed (its pid is gone)."""
    p = ip("netns", "list", check=False)
    for line in p.stdout.decode().splitlines():
        name = line.split()[0] if line.split() else ""
        m = NS_PATTERN.match(name)
        if m and not t.pid_alive(int(m.group(1))):
            ip("netns", "del", name, check=False)
            ip("link", "del", "tsf%sh" % m.group(1), check=False)


class Net:
    """The namespaces of one test: a switch (bridge) and one namespace per host."""

    def __init__(self):
        self.prefix = "tsf%d" % os.getpid()
        self.subnet = 10 + os.getpid() % 240
        self.namespaces = []
        self.root_link = self.prefix + "h"

    def addr(self, host):
        return "10.77.%d.%d" % (self.subnet, host)

    def ns(self, name):
        return "%s-%s" % (self.prefix, name)

    def exec_prefix(self, name):
        return ["ip", "netns", "exec", self.ns(name)]

    def add_ns(self, name):
        ip("netns", "add", self.ns(name))
        self.namespaces.append(self.ns(name))
        ip("-n", self.ns(name), "link", "set", "lo", "up")

    def build(self, hosts):
        """hosts: {name: last address byte}."""
        net = "10.77.%d." % self.subnet
        routes = ip("-4", "route", "show").stdout.decode() + ip("-4", "addr", "show").stdout.decode()
        if net in routes:
            raise RuntimeError("10.77.%d.0/24 is in use here" % self.subnet)
        self.add_ns("sw")
        sw = self.ns("sw")
        ip("-n", sw, "link", "add", "br0", "type", "bridge")
        ip("-n", sw, "link", "set", "br0", "up")
        for name, byte in hosts.items():
            self.add_ns(name)
            ip("-n", sw, "link", "add", name, "type", "veth", "peer", "name", "eth0", "netns", self.ns(name))
            ip("-n", sw, "link", "set", name, "master", "br0", "up")
            ip("-n", self.ns(name), "addr", "add", "%s/24" % self.addr(byte), "dev", "eth0")
            ip("-n", self.ns(name), "link", "set", "eth0", "up")
        # The test's own way in: one veth in the root namespace, on the same bridge.
        ip("link", "add", self.root_link, "type", "veth", "peer", "name", "host", "netns", sw)
        try:
            with open("/proc/sys/net/ipv6/conf/%s/disable_ipv6" % self.root_link, "w") as fh:
                fh.write("1")  # no IPv6 chatter from it
        except OSError:
            pass
        ip("-n", sw, "link", "set", "host", "master", "br0", "up")
        ip("addr", "add", "%s/24" % self.addr(1), "dev", self.root_link)
        ip("link", "set", self.root_link, "up")

    def cleanup(self):
        for name in reversed(self.namespaces):
            ip("netns", "del", name, check=False)
        ip("link", "del", self.root_link, check=False)  # gone with its peer already, normally
        self.namespaces = []


@pytest.fixture
def net():
    if not shutil.which("ip"):
        skip("no 'ip' command (iproute2)")
    if os.geteuid() != 0:
        skip("needs root to create network namespaces (ip netns add)")
    remove_stale()
    n = Net()
    try:
        try:
            n.build({"redis": 10, "srv": 20, "w1": 31, "w2": 32})
        except RuntimeError as e:
            skip("cannot set up network namespaces: %s" % e)
        yield n
    finally:
        n.cleanup()
        leftover = [x for x in ip("netns", "list", check=False).stdout.decode().split() if x.startswith(n.prefix)]
        assert not leftover, "namespaces left behind: %s" % leftover


def cut_a_worker_holding_a_task(net, redis, workers, timeout=30.0):
    """Cuts the link of a worker that holds a task entry and returns (entry, worker,
    seconds since it last renewed the entry) once the entry stayed unacknowledged
    under it with no result for it in Redis: it was not a result in flight."""
    by_id = {w.id: w for w in workers}
    deadline = time.time() + timeout
    while time.time() < deadline:
        for entry, owner in redis.pending().items():
            if owner not in by_id:
                continue
            ip("-n", net.ns(owner), "link", "set", "eth0", "down")
            time.sleep(0.3)
            idle = redis.held(entry, owner)
            if idle is not None:
                return entry, by_id[owner], idle
            ip("-n", net.ns(owner), "link", "set", "eth0", "up")
        time.sleep(0.01)
    raise AssertionError("no worker held a task for %.0f s" % timeout)


def test_farm_across_namespaces_survives_a_cut_link(net):
    d = t.new_tmp_dir("farm-netns")
    redis = f.Redis(os.path.join(d, "redis"), host=net.addr(10), port=6379, prefix=net.exec_prefix("redis"))
    server = t.Server(workers=0, data_dir=os.path.join(d, "data"), token=TOKEN, host=net.addr(20), port=8080,
                      prefix=net.exec_prefix("srv"),
                      extra_args=["--queue", "redis://%s:6379" % net.addr(10), "--lease-seconds", str(LEASE)])
    token_file = os.path.join(d, "worker-token")
    with open(token_file, "w") as fh:
        fh.write(TOKEN + "\n")
    workers = [f.FarmWorker(name, "http://%s:8080" % net.addr(20), "redis://%s:6379" % net.addr(10),
                            os.path.join(d, "cache-" + name), lease=LEASE, token_file=token_file,
                            prefix=net.exec_prefix(name), log_dir=d) for name in ("w1", "w2")]
    passed = False
    try:
        redis.start()
        server.start()
        c = server.client
        for w in workers:
            w.start()
        f.wait_for("both workers in GET /api/v1/workers",
                   lambda: {"w1", "w2"} <= {x["id"] for x in c.workers() if x["alive"]}, 20, 0.05)
        assert c.get_json("/api/v1/workers")["queue"] == "redis"
        # Each process really is in its own namespace.
        for w, name in zip(workers, ("w1", "w2")):
            assert os.readlink("/proc/%d/ns/net" % w.pid) != os.readlink("/proc/self/ns/net")
        assert os.readlink("/proc/%d/ns/net" % server.proc.pid) != os.readlink("/proc/%d/ns/net" % workers[0].pid)

        spec = dict(scene=c.scene_id(), **f.FARM_LONG)
        job = c.submit(spec)["id"]
        c.wait_samples(job, 2)
        entry, victim, idle = cut_a_worker_holding_a_task(net, redis, workers)
        vname = victim.id
        cut_at = time.time()
        try:
            # The other worker takes the task over once the lease has run out.
            f.wait_for("the task of the cut-off worker to be taken over",
                       lambda: redis.pending().get(entry) != vname, 4 * LEASE + 15, 0.05)
            took = time.time() - cut_at
            f.wait_for("the cut-off worker to drop out of GET /api/v1/workers",
                       lambda: vname not in {x["id"] for x in c.workers()}, 10, 0.1)
            # The cut fails nothing; the remaining worker may even have
            # finished the job by now (the drop-out waits for a heartbeat to
            # expire), so "done" is as good as "running".
            assert c.job(job)["state"] in ("running", "done"), c.job(job)
        finally:
            ip("-n", net.ns(vname), "link", "set", "eth0", "up")
        # Taken over only once a whole lease has passed since the victim's last renewal.
        assert idle + took >= LEASE - 0.1, "taken over %.2f s after the last renewal, before the lease" % (idle + took)

        st = c.wait_job(job, timeout=180)
        assert st["state"] == "done" and st["samples_done"] == spec["spp"], st
        t.assert_same_bits(c.rgb(job), t.reference_for(spec, "cornell.glb"), "job with a cut link vs offline")
        redis.assert_streams_empty()
        # The cut-off worker comes back by itself.
        f.wait_for("%s to rejoin" % vname, lambda: vname in {x["id"] for x in c.workers() if x["alive"]}, 40, 0.2)
        assert victim.alive()
        passed = True
    finally:
        for w in workers:
            w.stop(timeout=5)
        server.stop()
        redis.stop()
        if not passed:
            print("---- tessera-server log ----\n" + server.log()[-6000:])
            for w in workers:
                print("---- worker %s log ----\n%s" % (w.id, w.log()))
            print("---- redis log ----\n" + redis.log())
        else:
            shutil.rmtree(d, ignore_errors=True)


def test_a_worker_given_only_the_server_reaches_redis_beside_it(net):
    """Redis on the server's host, named by the server as redis://127.0.0.1:
    a worker on another host, given only the server's URL, joins the same
    Redis at the server's address (docs/farm.md)."""
    d = t.new_tmp_dir("farm-netns-beside")
    srv = net.addr(20)
    redis = f.Redis(os.path.join(d, "redis"), host=srv, port=6379, prefix=net.exec_prefix("srv"),
                    bind="127.0.0.1 " + srv)
    server = t.Server(workers=0, data_dir=os.path.join(d, "data"), token=TOKEN, host=srv, port=8080,
                      prefix=net.exec_prefix("srv"), extra_args=["--queue", "redis://127.0.0.1:6379"])
    token_file = os.path.join(d, "worker-token")
    with open(token_file, "w") as fh:
        fh.write(TOKEN + "\n")
    worker = f.FarmWorker("w1", "http://%s:8080/" % srv, None, os.path.join(d, "cache-w1"), token_file=token_file,
                          prefix=net.exec_prefix("w1"), log_dir=d)
    passed = False
    try:
        redis.start()
        server.start()
        c = server.client
        assert c.get_json("/api/v1/workers")["queue_url"] == "redis://127.0.0.1:6379"
        worker.start()
        f.wait_for("w1 in GET /api/v1/workers", lambda: "w1" in {x["id"] for x in c.workers() if x["alive"]}, 30, 0.1)
        assert "using redis://%s:6379" % srv in worker.log(), worker.log()
        spec = dict(scene=c.scene_id(), **t.SMALL)
        job = c.submit(spec)["id"]
        st = c.wait_job(job, timeout=120)
        assert st["state"] == "done", st
        t.assert_same_bits(c.rgb(job), t.reference_for(spec, "cornell.glb"), "job on a worker that found Redis")
        passed = True
    finally:
        worker.stop(timeout=5)
        server.stop()
        redis.stop()
        if not passed:
            print("---- tessera-server log ----\n" + server.log()[-6000:])
            print("---- worker w1 log ----\n" + worker.log())
            print("---- redis log ----\n" + redis.log())
        else:
            shutil.rmtree(d, ignore_errors=True)
