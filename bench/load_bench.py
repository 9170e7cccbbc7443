#!/usr/bin/env python3
"""The service under attack and load (issue 16's targets), measured and
printed, not a timed test:

  - WATCHERS event-stream watchers spread over JOBS running jobs,
  - SLOW slowloris connections (a header line every few seconds, reconnecting
    when the server drops them),
  - POLLERS clients polling GET /api/v1/jobs on kept-alive connections,

while /healthz and GET /api/v1/jobs/{id} are timed on fresh connections.
Reported: their p50/p99 latency, the server's peak RSS and thread count,
whether every watcher saw every preview of its job, and whether every job's
EXR is bit-identical to `tessera-worker render` with the same settings.
Exit status 1 if a target is missed (p99 < 100 ms, RSS < 300 MB, every
preview seen, bit-identical EXRs).

usage: load_bench.py BUILD_DIR [--watchers 1000] [--slow 500] [--pollers 20]
                     [--jobs 10] [--workers 1] [--quick]
"""
import argparse
import asyncio
import json
import multiprocessing
import os
import resource
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def proc_status(pid, key):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return 0


def http(url, method="GET", body=None, ctype=None):
    req = urllib.request.Request(url, data=body, method=method, headers={"Content-Type": ctype} if ctype else {})
    with urllib.request.urlopen(req, timeout=600) as r:
        return r.read()


def probe_latency(port, job, stop, out):
    """In its own process (the load's event loop would skew the timings):
    /healthz and GET /jobs/{id}, each on a fresh connection, every 50 ms."""
    health, status = [], []
    while not stop.is_set():
        for path, into in (("/healthz", health), ("/api/v1/jobs/" + job, status)):
            t0 = time.perf_counter()
            with socket.create_connection(("127.0.0.1", port), timeout=30) as s:
                s.sendall(("GET %s HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n" % path).encode())
                data = b""
                while True:
                    chunk = s.recv(65536)
                    if not chunk:
                        break
                    data += chunk
            assert data.startswith(b"HTTP/1.1 200"), data[:100]
            into.append(time.perf_counter() - t0)
        time.sleep(0.05)
    out.put((health, status))


async def watcher(port, job, seen, stop):
    """Counts the preview events of one stream until `done`."""
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    writer.write(("GET /api/v1/jobs/%s/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n" % job).encode())
    await writer.drain()
    previews = 0
    try:
        while not stop.is_set():
            line = await reader.readline()
            if not line:
                break
            if line.startswith(b"event: preview"):
                previews += 1
            elif line.startswith(b"event: done") or line.startswith(b"event: failed"):
                break
    finally:
        writer.close()
    seen.append((job, previews))


async def slowloris(port, stop, counters):
    while not stop.is_set():
        try:
            reader, writer = await asyncio.open_connection("127.0.0.1", port)
            writer.write(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            n = 0
            while not stop.is_set():
                await asyncio.sleep(3)
                n += 1
                writer.write(b"X-Slow-%d: 1\r\n" % n)
                await writer.drain()
                if reader.at_eof():
                    break
            writer.close()
        except (ConnectionError, OSError):
            pass
        counters["slow_reconnects"] += 1
        await asyncio.sleep(0.1)


async def poller(port, stop, counters):
    reader, writer = await asyncio.open_connection("127.0.0.1", port)
    while not stop.is_set():
        writer.write(b"GET /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        await writer.drain()
        head = await reader.readuntil(b"\r\n\r\n")
        length = int([l for l in head.split(b"\r\n") if l.lower().startswith(b"content-length:")][0].split(b":")[1])
        await reader.readexactly(length)
        counters["polls"] += 1
        await asyncio.sleep(0.05)
    writer.close()


def pct(values, q):
    s = sorted(values)
    return s[min(len(s) - 1, int(q * len(s)))] if s else float("nan")


async def run(args, port, pid, jobs):
    stop = asyncio.Event()
    counters = {"slow_reconnects": 0, "polls": 0}
    seen = []
    tasks = [asyncio.ensure_future(slowloris(port, stop, counters)) for _ in range(args.slow)]
    tasks += [asyncio.ensure_future(poller(port, stop, counters)) for _ in range(args.pollers)]
    watchers = [asyncio.ensure_future(watcher(port, jobs[i % len(jobs)], seen, stop)) for i in range(args.watchers)]
    probe_stop, probe_out = multiprocessing.Event(), multiprocessing.Queue()
    probe = multiprocessing.Process(target=probe_latency, args=(port, jobs[0], probe_stop, probe_out))
    probe.start()
    peak_rss = peak_threads = 0
    t0 = time.time()
    while not all(w.done() for w in watchers) and time.time() - t0 < args.timeout:
        peak_rss = max(peak_rss, proc_status(pid, "VmRSS"))
        peak_threads = max(peak_threads, proc_status(pid, "Threads"))
        await asyncio.sleep(0.05)
    probe_stop.set()
    health, status = probe_out.get(timeout=60)
    probe.join(10)
    stop.set()
    await asyncio.sleep(0.2)
    for t in tasks + watchers:
        t.cancel()
    await asyncio.gather(*tasks, *watchers, return_exceptions=True)
    return seen, {
        "healthz_p50_ms": 1000 * pct(health, 0.5), "healthz_p99_ms": 1000 * pct(health, 0.99),
        "job_status_p50_ms": 1000 * pct(status, 0.5), "job_status_p99_ms": 1000 * pct(status, 0.99),
        "samples": len(health), "peak_rss_mb": peak_rss / 1024.0, "peak_threads": peak_threads,
        "watchers_finished": len(seen),
        "slow_reconnects": counters["slow_reconnects"], "polls": counters["polls"], "seconds": time.time() - t0,
    }


def main():
    p = argparse.ArgumentParser()
    p.add_argument("build")
    p.add_argument("--watchers", type=int, default=1000)
    p.add_argument("--slow", type=int, default=500)
    p.add_argument("--pollers", type=int, default=20)
    p.add_argument("--jobs", type=int, default=10)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--spp", type=int, default=256)
    p.add_argument("--timeout", type=float, default=600)
    p.add_argument("--quick", action="store_true", help="100 watchers, 50 slow, 4 pollers, 3 jobs")
    args = p.parse_args()
    if args.quick:
        args.watchers, args.slow, args.pollers, args.jobs, args.spp = 100, 50, 4, 3, 64
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))

    sys.path.insert(0, os.path.join(HERE, "..", "tests", "e2e"))
    os.environ.setdefault("TESSERA_BIN_DIR", os.path.join(args.build, "bin"))
    os.environ.setdefault("TESSERA_TEST_TMP", os.path.join(args.build, "test-tmp"))
    import tessera_e2e as t  # the offline reference renders and EXR readers

    scene_file = os.path.join(args.build, "scenes", "cornell.glb")
    data = tempfile.mkdtemp(prefix="load-bench-")
    port = free_port()
    n = args.watchers + args.slow + args.pollers + 64
    server = subprocess.Popen([os.path.join(args.build, "bin", "tessera-server"), "--listen", "127.0.0.1:%d" % port,
                               "--data", data, "--workers", str(args.workers),
                               "--max-connections", str(n + 100), "--max-connections-per-client", str(n + 100),
                               "--max-event-streams", str(args.watchers + 10),
                               "--max-event-streams-per-client", str(args.watchers + 10)],
                              stderr=subprocess.DEVNULL)
    try:
        url = "http://127.0.0.1:%d" % port
        for _ in range(200):
            try:
                http(url + "/healthz")
                break
            except OSError:
                time.sleep(0.05)
        idle_rss = proc_status(server.pid, "VmRSS") / 1024.0
        with open(scene_file, "rb") as f:
            scene = json.loads(http(url + "/api/v1/scenes", "POST", f.read(), "model/gltf-binary"))["id"]
        specs, jobs, expected = [], [], {}
        for i in range(args.jobs):
            spec = {"scene": scene, "width": 64, "height": 48, "spp": args.spp, "seed": i + 1}
            job = json.loads(http(url + "/api/v1/jobs", "POST", json.dumps(spec).encode(), "application/json"))["id"]
            specs.append(spec)
            jobs.append(job)
        seen, result = asyncio.run(run(args, port, server.pid, jobs))
        # Every preview: as many as the stream of the ended job replays (one a pass).
        for job in jobs:
            text = urllib.request.urlopen(url + "/api/v1/jobs/%s/events" % job, timeout=60).read().decode()
            expected[job] = text.count("event: preview")
        missing = sum(1 for job, n in seen if n != expected[job]) + (args.watchers - len(seen))
        result["watchers_missing_previews"] = missing
        identical = True
        for spec, job in zip(specs, jobs):
            exr = http(url + "/api/v1/jobs/%s/image.exr" % job)
            ref = t.offline_render(scene_file, spec["width"], spec["height"], spec["spp"], seed=spec["seed"])
            got = t.rgb(exr)
            identical = identical and got.shape == ref.shape and (got.view("uint32") == ref.view("uint32")).all()
        result.update({"idle_rss_mb": idle_rss, "exrs_bit_identical": bool(identical)})
    finally:
        server.terminate()
        server.wait(timeout=30)
    print(json.dumps(result, indent=1))
    ok = (result["healthz_p99_ms"] < 100 and result["job_status_p99_ms"] < 100 and result["peak_rss_mb"] < 300
          and result["exrs_bit_identical"] and result["watchers_missing_previews"] == 0)
    print("targets met" if ok else "targets MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
