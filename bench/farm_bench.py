#!/usr/bin/env python3
"""Farm benchmark (printed, never asserted): samples/s of the same job with
1 and 2 workers of one thread each, on the embedded queue and on Redis
Streams (a real redis-server on a free loopback port), in pairs of runs in
alternating order so that machine noise hits both alike; medians and bests.

usage: farm_bench.py BUILD_DIR [--quick] [--out DIR]
"""
import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from service_bench import Server, free_port, request  # noqa: E402


class Redis:
    def __init__(self, workdir):
        self.port = free_port()
        self.proc = subprocess.Popen(["redis-server", "--port", str(self.port), "--bind", "127.0.0.1", "--save", "",
                                      "--appendonly", "no", "--dir", workdir], stdout=subprocess.DEVNULL)
        for _ in range(100):
            if subprocess.run(["redis-cli", "-p", str(self.port), "ping"], capture_output=True).stdout.strip() == b"PONG":
                return
            time.sleep(0.05)
        raise RuntimeError("redis-server did not start")

    def stop(self):
        self.proc.terminate()
        self.proc.wait(timeout=30)


def wait_for_workers(server, count, timeout=30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        listed = request(server.url + "/api/v1/workers")["workers"]
        if sum(1 for w in listed if w.get("alive")) >= count:
            return
        time.sleep(0.05)
    raise RuntimeError("fewer than %d workers alive after %.0f s" % (count, timeout))


def run(build, queue, workers, spec, scene, probe):
    with tempfile.TemporaryDirectory() as data:
        redis = Redis(data) if queue == "redis" else None
        extra = ["--threads-per-worker", "1"] + (["--queue", "redis://127.0.0.1:%d" % redis.port] if redis else [])
        server = Server(build, data, workers=workers, extra=extra)
        try:
            job = dict(spec, scene=server.upload(scene, "scenes"), probe=server.upload(probe, "probes"))
            # Both queues' workers start (the farm's announce themselves over
            # Redis) and render a 1-spp pass of the job first, before the clock
            # starts: an embedded worker loads the image reader with its first
            # probe (0.3-0.5 s here) where a farm worker loads it at start, and
            # a short timed job would count that against one queue only. The
            # pass has a tile for every worker.
            wait_for_workers(server, workers)
            server.job(dict(job, spp=1, tile=16))
            _, done = server.job(job)
        finally:
            server.stop()
            if redis:
                redis.stop()
    return spec["width"] * spec["height"] * spec["spp"] / done


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    if not shutil.which("redis-server"):
        print("farm_bench: redis-server not found (Debian package redis-server); skipped")
        return 0
    build = os.path.abspath(args.build)
    out = args.out or os.path.join(build, "bench")
    os.makedirs(out, exist_ok=True)
    spec = {"width": 128, "height": 128, "spp": 16} if args.quick else {"width": 256, "height": 256, "spp": 256}
    scene = os.path.join(build, "scenes", "probe_scene.glb")
    probe = os.path.join(build, "scenes", "sky.hdr")
    pairs = 2 if args.quick else 5
    rows = []
    for workers in (1, 2):
        rate = {"embedded": [], "redis": []}
        # Pairs in alternating order: whichever runs first in a pair meets a
        # different machine state (caches, other tenants) than the second.
        for k in range(pairs):
            for queue in ("embedded", "redis") if k % 2 == 0 else ("redis", "embedded"):
                rate[queue].append(run(build, queue, workers, spec, scene, probe))
        med = {q: statistics.median(v) for q, v in rate.items()}
        best = {q: max(v) for q, v in rate.items()}
        rows.append((workers, med["embedded"], med["redis"], best["embedded"], best["redis"]))
    print("job %dx%d @ %d spp, workers of one thread, %d runs each in alternating order" % (
        spec["width"], spec["height"], spec["spp"], pairs))
    print("%-8s %18s %18s %12s %12s" % ("workers", "embedded Msamp/s", "redis Msamp/s", "median r/e", "best r/e"))
    with open(os.path.join(out, "farm_bench.csv"), "w") as f:
        f.write("workers,embedded_samples_per_s_median,redis_samples_per_s_median,ratio_median,ratio_best\n")
        for w, e, r, be, br in rows:
            print("%-8d %18.3f %18.3f %12.3f %12.3f" % (w, e / 1e6, r / 1e6, r / e, br / be))
            f.write("%d,%.1f,%.1f,%.4f,%.4f\n" % (w, e, r, r / e, br / be))
    return 0


if __name__ == "__main__":
    sys.exit(main())
