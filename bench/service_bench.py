#!/usr/bin/env python3
"""Service benchmarks (issue: render service), printed, never asserted:
  - overhead: the same job through tessera-server with one local worker
    against `tessera-worker render`, run side by side (alternating);
  - first preview: time from POST /jobs to the first `preview` event;
  - memory: the server's RSS idle, and after jobs ran (it must not grow
    with passes or requests);
  - the lock: how long a status request waits while a large job's PNG
    preview is being encoded (the encoding must not hold the scheduler).

usage: service_bench.py BUILD_DIR [--quick] [--out DIR]
"""
import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def request(url, method="GET", body=None, headers=None):
    req = urllib.request.Request(url, data=body, method=method, headers=headers or {})
    with urllib.request.urlopen(req, timeout=600) as res:
        return json.loads(res.read())


def rss_mb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


class Server:
    def __init__(self, build, data, workers=1, extra=()):
        self.port = free_port()
        self.url = "http://127.0.0.1:%d" % self.port
        self.proc = subprocess.Popen([os.path.join(build, "bin", "tessera-server"), "--listen", "127.0.0.1:%d" % self.port,
                                      "--data", data, "--workers", str(workers)] + list(extra), stderr=subprocess.DEVNULL)
        for _ in range(200):
            try:
                urllib.request.urlopen(self.url + "/healthz", timeout=1)
                return
            except OSError:
                time.sleep(0.05)
        raise RuntimeError("server did not start")

    def upload(self, path, kind):
        with open(path, "rb") as f:
            return request(self.url + "/api/v1/" + kind, "POST", f.read(), {"Content-Type": "application/octet-stream"})["id"]

    def job(self, spec):
        """Submits a job; returns (seconds to the first preview event, seconds to done)."""
        start = time.monotonic()
        job = request(self.url + "/api/v1/jobs", "POST", json.dumps(spec).encode(), {"Content-Type": "application/json"})
        first = None
        with urllib.request.urlopen(self.url + "/api/v1/jobs/%s/events" % job["id"], timeout=600) as stream:
            event = None
            for raw in stream:
                line = raw.decode().strip()
                if line.startswith("event:"):
                    event = line.split(":", 1)[1].strip()
                    if event == "preview" and first is None:
                        first = time.monotonic() - start
                    if event in ("done", "failed", "canceled"):
                        break
        done = time.monotonic() - start
        if event != "done":
            status = request(self.url + "/api/v1/jobs/" + job["id"])
            raise RuntimeError("job ended with %s: %s" % (event, status.get("error")))
        return first, done

    def stop(self):
        self.proc.terminate()
        self.proc.wait(timeout=30)


def status_while_encoding(server, scene_id, size):
    """A size x size, 1-spp job; then three PNG previews of it, each while
    another thread polls the job's status. Returns (slowest PNG request,
    slowest status request made meanwhile), in seconds."""
    job = request(server.url + "/api/v1/jobs", "POST",
                  json.dumps({"scene": scene_id, "width": size, "height": size, "spp": 1}).encode(),
                  {"Content-Type": "application/json"})["id"]
    status_url = server.url + "/api/v1/jobs/" + job
    while request(status_url)["state"] not in ("done", "failed", "canceled"):
        time.sleep(0.1)
    png_url = status_url + "/image.png?exposure=%g"
    urllib.request.urlopen(png_url % 0.5, timeout=600).read()  # the film is read back once, not timed
    slowest_png = slowest_status = 0.0
    for exposure in (1, 2, 3):  # another exposure each time: not from the preview cache
        stop, worst = threading.Event(), [0.0]

        def poll():
            while not stop.is_set():
                start = time.monotonic()
                request(status_url)
                worst[0] = max(worst[0], time.monotonic() - start)

        poller = threading.Thread(target=poll)
        poller.start()
        start = time.monotonic()
        urllib.request.urlopen(png_url % exposure, timeout=600).read()
        slowest_png = max(slowest_png, time.monotonic() - start)
        stop.set()
        poller.join()
        slowest_status = max(slowest_status, worst[0])
    return slowest_png, slowest_status


def offline(build, scene, probe, w, h, spp, out):
    start = time.monotonic()
    subprocess.run([os.path.join(build, "bin", "tessera-worker"), "render", scene, "--probe", probe, "--width", str(w),
                    "--height", str(h), "--spp", str(spp), "--quiet", "-o", out], check=True)
    return time.monotonic() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    build = os.path.abspath(args.build)
    out = args.out or os.path.join(build, "bench")
    os.makedirs(out, exist_ok=True)
    w, h, spp, runs = (256, 256, 64, 2) if args.quick else (512, 512, 256, 3)
    scene = os.path.join(build, "scenes", "probe_scene.glb")
    probe = os.path.join(build, "scenes", "sky.hdr")
    with tempfile.TemporaryDirectory() as data:
        server = Server(build, data)
        try:
            time.sleep(0.5)
            idle = rss_mb(server.proc.pid)
            sid, pid = server.upload(scene, "scenes"), server.upload(probe, "probes")
            spec = {"scene": sid, "probe": pid, "width": w, "height": h, "spp": spp}
            service, local, previews = [], [], []
            for _ in range(runs):  # alternate so that machine noise hits both alike
                first, done = server.job(spec)
                service.append(done)
                previews.append(first)
                local.append(offline(build, scene, probe, w, h, spp, os.path.join(out, "service_bench_offline.exr")))
            demo_first, _ = server.job({"scene": sid, "probe": pid, "width": 640, "height": 480, "spp": 16})
            after = rss_mb(server.proc.pid)
            lock_size = 1024 if args.quick else 3072
            png_s, status_s = status_while_encoding(server, server.upload(os.path.join(build, "scenes", "cornell.glb"),
                                                                          "scenes"), lock_size)
        finally:
            server.stop()
    best_service, best_local = min(service), min(local)
    rows = [
        ("job", "%dx%d @ %d spp, 1 worker" % (w, h, spp)),
        ("offline render (best of %d)" % runs, "%.3f s" % best_local),
        ("through the service (best of %d)" % runs, "%.3f s" % best_service),
        ("service / offline", "%.3f" % (best_service / best_local)),
        ("first preview after POST (this job)", "%.3f s" % min(previews)),
        ("first preview, 640x480 demo-sized job", "%.3f s" % demo_first),
        ("server RSS idle", "%.1f MB" % idle),
        ("server RSS after %d jobs" % (runs + 1), "%.1f MB" % after),
        ("%dx%d PNG preview (slowest of 3)" % (lock_size, lock_size), "%.3f s" % png_s),
        ("slowest status request meanwhile", "%.3f s" % status_s),
    ]
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print("%-*s  %s" % (width, k, v))
    with open(os.path.join(out, "service_bench.csv"), "w") as f:
        f.write("width,height,spp,offline_s,service_s,ratio,first_preview_s,demo_first_preview_s,rss_idle_mb,rss_after_mb,"
                "lock_png_size,lock_png_s,lock_status_s\n")
        f.write("%d,%d,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.1f,%.1f,%d,%.4f,%.4f\n" % (
            w, h, spp, best_local, best_service, best_service / best_local, min(previews), demo_first, idle, after,
            lock_size, png_s, status_s))


if __name__ == "__main__":
    sys.exit(main())
