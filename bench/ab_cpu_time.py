#!/usr/bin/env python3
"""CPU time of two tessera-worker builds, side by side, on every bundled and suite scene.

  bench/ab_cpu_time.py --before OLD/bin/tessera-worker --after build/bin/tessera-worker \\
      --scenes build/scenes [--size 96] [--spp 64] [--rounds 6] [--threads 1] [--only a,b]

Each scene is rendered `rounds` times by each build, alternating (ABBA...),
so that a machine whose speed drifts over minutes drifts for both; the
figure is user + system CPU time of the whole process (start-up included),
which wanders less than wall time on a shared machine. Prints per scene the
median of each, the ratio after/before of the medians and of the fastest
runs. The fastest-run ratio is the steadier one where the noise is
one-sided (other load only ever slows a run down).
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys


def scenes(root):
    yield "cornell", os.path.join(root, "cornell.gltf"), None
    yield "cornell_glossy", os.path.join(root, "cornell_glossy.glb"), None
    yield "probe_scene", os.path.join(root, "probe_scene.glb"), os.path.join(root, "sky.hdr")
    suite = os.path.join(root, "suite")
    with open(os.path.join(suite, "manifest.json")) as f:
        for s in json.load(f)["scenes"]:
            yield s["name"], os.path.join(suite, s["scene"]), os.path.join(suite, s["probe"]) if s["probe"] else None


def cpu_seconds(cmd):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", required=True)
    ap.add_argument("--after", required=True)
    ap.add_argument("--scenes", required=True, help="BUILD/scenes")
    ap.add_argument("--size", type=int, default=96)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--only", default="", help="comma-separated scene names")
    a = ap.parse_args()
    only = set(filter(None, a.only.split(",")))
    out = "/tmp/ab_cpu_time_%d.exr" % os.getpid()
    print("%-16s %10s %10s %8s %8s" % ("scene", "before s", "after s", "median", "fastest"))
    worst = 0.0
    for name, scene, probe in scenes(a.scenes):
        if only and name not in only:
            continue
        times = {"before": [], "after": []}
        for r in range(a.rounds):
            order = ("before", "after") if r % 2 == 0 else ("after", "before")
            for which in order:
                cmd = [getattr(a, which), "render", scene, "--width", str(a.size), "--height", str(a.size),
                       "--spp", str(a.spp), "--threads", str(a.threads), "--quiet", "-o", out]
                if probe:
                    cmd[3:3] = ["--probe", probe]
                times[which].append(cpu_seconds(cmd))
        mb, ma = statistics.median(times["before"]), statistics.median(times["after"])
        fastest = min(times["after"]) / min(times["before"])
        worst = max(worst, fastest)
        print("%-16s %10.3f %10.3f %8.3f %8.3f" % (name, mb, ma, ma / mb, fastest), flush=True)
    if os.path.exists(out):
        os.remove(out)
    print("largest fastest-run ratio after/before: %.3f" % worst)
    return 0


if __name__ == "__main__":
    sys.exit(main())
