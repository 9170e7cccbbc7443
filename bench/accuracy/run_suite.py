#!/usr/bin/env python3
"""Speed against accuracy: every suite scene (BUILD/scenes/suite/, made by
tests/scenes/suite.py) with every strategy (bsdf, light, mis balance, mis
power), rendered by `tessera-worker render` at 1, 2, 4, ... spp until a time
budget is spent, each render measured against a converged reference.

usage: run_suite.py [--build BUILD] [--out DIR] [--quick] [--scenes a,b]
                    [--strategies bsdf,light,mis,mis-power,mis-comp,mis-nocomp] [--budget S]
                    [--size PX] [--manifest FILE] [--no-venv]

Strategies light-sa and mis-sa (not run unless named) are light and mis with
emissive triangles sampled by solid angle (--triangle-sampling solid_angle);
the others sample them by area.

Per render: wall time, render time (the CLI's own, without loading), samples/s,
Mpaths/s and Mrays/s (the CLI's summary line), relMSE = mean((x - ref)^2 /
(ref^2 + 1e-2)) and RMSE against the reference, the non-finite sample count
(EXR attribute tessera:nonfinite_samples), the largest pixel value, and the
image mean's deviation from the reference mean in standard errors (z, from
the variance channels of both images, worst channel).

The reference is a MIS render with its own seed, as many samples as make its
noise (the relMSE its own variance contributes, estimated from its variance
channels) a tenth of the smallest error the table asks about, within a time
cap; it is cached in OUT/references/ under a key of the scene, the probe,
the settings and the tessera-worker binary, and its noise is reported.

Outputs in OUT (default BUILD/bench, or $BENCH_OUT):
  accuracy.csv                   every render
  accuracy_summary.md            the table (also printed): time to relMSE 1e-2
                                 and 1e-3, fitted slope, relMSE at the budget,
                                 worst |z|, non-finite samples, Mrays/s
  accuracy/<scene>_convergence.png   relMSE against render time, log-log, all
                                 strategies, the ideal slope -1, the thresholds
                                 and the reference's noise floor
  accuracy/<scene>_equal_time.png    the strategies at equal render time, with
                                 the reference and per-pixel relative error
  references/                    cached references (EXR + JSON)

Python: numpy and matplotlib from bench/.venv, the venv bench/requirements.txt
pins (shared with the Mitsuba comparison; bench/mitsuba/setup_venv.sh creates
it). Without it (BENCH_SKIP_MITSUBA=1 or no PyPI) the harness runs on Debian's
python3-numpy and draws the charts only if python3-matplotlib is there.
"""
import argparse
import csv
import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
BENCH = os.path.dirname(HERE)
ROOT = os.path.dirname(BENCH)
VENV_PY = os.path.join(BENCH, ".venv", "bin", "python")

STRATEGIES = {
    "bsdf": ["--strategy", "bsdf"],
    "light": ["--strategy", "light"],
    "mis": ["--strategy", "mis"],
    "mis-power": ["--strategy", "mis", "--mis-heuristic", "power"],
    # MIS with and without the environment's compensated table (Karlik et
    # al. 2019); plain "mis" is the renderer's default (compensated).
    "mis-comp": ["--strategy", "mis", "--mis-compensation", "on"],
    "mis-nocomp": ["--strategy", "mis", "--mis-compensation", "off"],
    "light-sa": ["--strategy", "light", "--triangle-sampling", "solid_angle"],
    "mis-sa": ["--strategy", "mis", "--triangle-sampling", "solid_angle"],
    "mis-adaptive": ["--strategy", "mis", "--mis-allocation", "adaptive"],
    "light-tree": ["--strategy", "light", "--light-sampler", "tree"],
    "mis-tree": ["--strategy", "mis", "--light-sampler", "tree"],
}
# What runs unless --strategies names others. The reference is always mis
# with area sampling (its own technique does not matter: it is converged).
DEFAULT_STRATEGIES = ["bsdf", "light", "mis", "mis-power"]
COLORS = {"bsdf": "#d62728", "light": "#1f77b4", "mis": "#2ca02c", "mis-power": "#9467bd", "mis-comp": "#ff7f0e",
          "mis-nocomp": "#8c564b", "light-sa": "#17becf", "mis-sa": "#bcbd22", "light-tree": "#e377c2",
          "mis-tree": "#7f7f7f"}
THRESHOLDS = (1e-2, 1e-3)

# Quick: tiny images and a ladder of x4 steps (every render is a process, and
# starting one costs ~0.2 s of CPU), about a minute and a half on 2 idle
# cores. Full: 128 x 128, x2 steps, an extra render per strategy at exactly
# equal time for the image grid.
MODES = {
    "quick": {"size": 32, "budget": 0.5, "step": 4, "min_spp": 64, "max_spp": 4096, "ref_cap": 2.0,
              "ref_target": 1e-4, "ref_pilot": 8, "equal_time_renders": False},
    "full": {"size": 128, "budget": 10.0, "step": 2, "min_spp": 16, "max_spp": 65536, "ref_cap": 60.0,
             "ref_target": 1e-4, "ref_pilot": 16, "equal_time_renders": True},
}

SUMMARY_RE = re.compile(r"rendered (\d+)x(\d+) at (\d+) spp \(([\w-]+)\) in ([\d.]+) s \(load ([\d.]+) s\): "
                        r"([\d.]+) Mpaths/s, ([\d.]+) Mrays/s, ([\d.]+) rays/path")


# -- the Python environment ---------------------------------------------------
def ensure_environment(args):
    """Re-executes in bench/.venv (created or updated from bench/requirements.txt
    by bench/mitsuba/setup_venv.sh) unless that is impossible or unwanted."""
    if args.no_venv or os.environ.get("TESSERA_ACCURACY_IN_VENV") == "1":
        return
    if os.path.realpath(sys.prefix) == os.path.realpath(os.path.join(BENCH, ".venv")):
        return
    setup = os.path.join(BENCH, "mitsuba", "setup_venv.sh")
    skip = os.environ.get("BENCH_SKIP_MITSUBA", "0") == "1"
    if not skip and os.path.exists(setup):
        if subprocess.call([setup]) != 0:
            print("run_suite: cannot set up bench/.venv; trying what is installed", file=sys.stderr)
    if os.path.exists(VENV_PY) and subprocess.call([VENV_PY, "-c", "import numpy, matplotlib"],
                                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) == 0:
        os.environ["TESSERA_ACCURACY_IN_VENV"] = "1"
        os.execv(VENV_PY, [VENV_PY, os.path.abspath(__file__)] + sys.argv[1:])
    print("run_suite: bench/.venv unavailable; using %s" % sys.executable, file=sys.stderr)


# -- rendering ----------------------------------------------------------------
def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while True:
            block = f.read(1 << 20)
            if not block:
                break
            h.update(block)
    return h.hexdigest()


class Renderer:
    def __init__(self, worker, size, threads):
        self.worker, self.size, self.threads = worker, size, threads

    def render(self, scene, strategy, spp, seed, out):
        cmd = [self.worker, "render", scene["path"]]
        if scene.get("probe_path"):
            cmd += ["--probe", scene["probe_path"]]
        cmd += ["--width", str(self.size), "--height", str(self.size), "--spp", str(spp), "--seed", str(seed),
                "--sampler", "independent", "--variance", "-o", out] + STRATEGIES[strategy]
        if self.threads:
            cmd += ["--threads", str(self.threads)]
        start = time.monotonic()
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wall = time.monotonic() - start
        if p.returncode != 0:
            raise RuntimeError("%s failed (%d): %s" % (" ".join(cmd), p.returncode, p.stderr.strip()[-500:]))
        m = SUMMARY_RE.search(p.stderr)
        if not m:
            raise RuntimeError("no summary line from %s: %s" % (" ".join(cmd), p.stderr[-500:]))
        return {"wall_s": wall, "render_s": float(m.group(5)), "load_s": float(m.group(6)),
                "mpaths_s": float(m.group(7)), "mrays_s": float(m.group(8)), "rays_per_path": float(m.group(9))}


def load_image(path):
    from exr import read_tessera
    rgb, var, attrs = read_tessera(path)
    return rgb.astype("float64"), var.astype("float64"), int(attrs.get("tessera:nonfinite_samples", "0"))


def reference_noise(ref, ref_var):
    """The relMSE a reference's own noise adds to every measurement against it."""
    return float((ref_var / (ref * ref + 1e-2)).mean())


def make_reference(renderer, scene, mode, refs_dir, worker_hash):
    import numpy as np
    key_src = json.dumps({"scene": sha256_file(scene["path"]),
                          "probe": sha256_file(scene["probe_path"]) if scene.get("probe_path") else None,
                          "size": renderer.size, "worker": worker_hash, "target": mode["ref_target"],
                          "cap": mode["ref_cap"], "version": 1}, sort_keys=True)
    key = hashlib.sha256(key_src.encode()).hexdigest()[:16]
    base = os.path.join(refs_dir, "%s_%dpx_%s" % (scene["name"], renderer.size, key))
    if os.path.exists(base + ".json") and os.path.exists(base + ".exr"):
        meta = json.load(open(base + ".json"))
        ref, var, _ = load_image(base + ".exr")
        meta["cached"] = True
        return ref, var, meta
    seed = 7340033  # no ladder render uses it
    pilot = mode["ref_pilot"]
    tmp = base + ".pilot.exr"
    stats = renderer.render(scene, "mis", pilot, seed, tmp)
    ref, var, _ = load_image(tmp)
    noise = reference_noise(ref, var)
    per_spp = max(stats["render_s"], 1e-3) / pilot
    want = pilot * noise / mode["ref_target"] if noise > 0 else pilot
    spp = 2 ** math.ceil(math.log2(max(want, pilot)))
    while spp > pilot and spp * per_spp > mode["ref_cap"]:
        spp //= 2
    if spp > pilot:
        stats = renderer.render(scene, "mis", spp, seed, base + ".exr")
        os.remove(tmp)
    else:
        os.replace(tmp, base + ".exr")
        spp = pilot
    ref, var, nonfinite = load_image(base + ".exr")
    meta = {"scene": scene["name"], "spp": spp, "seed": seed, "size": renderer.size, "render_s": stats["render_s"],
            "noise_relmse": reference_noise(ref, var), "nonfinite": nonfinite, "key": key_src,
            "max_value": float(ref.max()), "mean": float(ref.mean())}
    with open(base + ".json", "w") as f:
        json.dump(meta, f, indent=1)
    meta["cached"] = False
    if not np.isfinite(ref).all():
        raise RuntimeError("reference for %s is not finite" % scene["name"])
    return ref, var, meta


def measure(img, var, ref, ref_var):
    import numpy as np
    d = img - ref
    n = img.shape[0] * img.shape[1]
    relmse = float((d * d / (ref * ref + 1e-2)).mean())
    z = 0.0
    for c in range(3):
        se = math.sqrt(float(var[..., c].sum() + ref_var[..., c].sum())) / n
        diff = float(img[..., c].mean() - ref[..., c].mean())
        zc = diff / se if se > 0 else (0.0 if diff == 0 else math.copysign(math.inf, diff))
        if abs(zc) > abs(z):
            z = zc
    return {"relmse": relmse, "rmse": float(np.sqrt((d * d).mean())), "max_value": float(img.max()), "z": z,
            "finite": bool(np.isfinite(img).all())}


def fit_slope(points, floor):
    """Least-squares slope of log relMSE against log spp, over points with
    spp >= 4 whose error is well above the reference's noise floor."""
    import numpy as np
    use = [(s, e - floor) for s, e in points if s >= 4 and e > 3 * floor and e - floor > 0]
    if len(use) < 3:
        return None
    x = np.log([s for s, _ in use])
    y = np.log([e for _, e in use])
    return float(np.polyfit(x, y, 1)[0])


def time_to(points, threshold):
    """Render time at which the (noise-corrected) relMSE first reaches
    threshold, interpolated log-log between ladder points: (seconds, measured).
    Beyond the ladder it extrapolates from the last point along slope -1."""
    pts = [(t, e) for t, e in points if t > 0]
    if not pts:
        return None, False
    for (t0, e0), (t1, e1) in zip([(None, None)] + pts[:-1], pts):
        if e1 <= threshold:
            if t0 is None or e0 <= 0 or e1 <= 0 or e0 == e1:
                return t1, True
            a = (math.log(threshold) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + a * (math.log(t1) - math.log(t0))), True
    t, e = pts[-1]
    return t * e / threshold, False


# -- the run ------------------------------------------------------------------
def run(args):
    import numpy as np
    mode_name = "quick" if args.quick else "full"
    mode = dict(MODES[mode_name])
    if args.size:
        mode["size"] = args.size
    if args.budget:
        mode["budget"] = args.budget
    build = os.path.abspath(args.build)
    out = os.path.abspath(args.out or os.environ.get("BENCH_OUT") or os.path.join(build, "bench"))
    worker = os.path.join(build, "bin", "tessera-worker")
    manifest_path = os.path.abspath(args.manifest) if args.manifest else os.path.join(build, "scenes", "suite",
                                                                                      "manifest.json")
    suite_dir = os.path.dirname(manifest_path)  # scene and probe paths are relative to the manifest
    for f in (worker, manifest_path):
        if not os.path.exists(f):
            print("run_suite: missing %s (build first: the tessera-worker and scenes targets)" % f, file=sys.stderr)
            return 2
    manifest = json.load(open(manifest_path))["scenes"]
    wanted = args.scenes.split(",") if args.scenes else None
    scenes = []
    for s in manifest:
        if wanted and s["name"] not in wanted:
            continue
        s = dict(s)
        s["path"] = os.path.join(suite_dir, s["scene"])
        s["probe_path"] = os.path.join(suite_dir, s["probe"]) if s.get("probe") else None
        scenes.append(s)
    strategies = args.strategies.split(",") if args.strategies else list(DEFAULT_STRATEGIES)
    for s in strategies:
        if s not in STRATEGIES:
            print("run_suite: unknown strategy %s" % s, file=sys.stderr)
            return 2
    charts = os.path.join(out, "accuracy")
    renders = os.path.join(charts, "renders")
    refs_dir = os.path.join(out, "references")
    for d in (charts, renders, refs_dir):
        os.makedirs(d, exist_ok=True)
    renderer = Renderer(worker, mode["size"], args.threads)
    worker_hash = sha256_file(worker)
    print("== speed against accuracy (%s): %d scenes x %d strategies, %dx%d px, %.1f s per strategy, "
          "%d cores, load average %s" % (mode_name, len(scenes), len(strategies), mode["size"], mode["size"],
                                         mode["budget"], os.cpu_count(), open("/proc/loadavg").read().split()[0]),
          flush=True)
    started = time.monotonic()
    rows, results, problems = [], {}, []
    for scene in scenes:
        t0 = time.monotonic()
        ref, ref_var, ref_meta = make_reference(renderer, scene, mode, refs_dir, worker_hash)
        floor = ref_meta["noise_relmse"]
        rows.append({"scene": scene["name"], "strategy": "reference(mis)", "kind": "reference", "spp": ref_meta["spp"],
                     "seed": ref_meta["seed"], "size": mode["size"], "render_s": ref_meta["render_s"],
                     "relmse": "", "relmse_corrected": "", "rmse": "", "ref_noise_relmse": floor,
                     "nonfinite": ref_meta["nonfinite"], "max_value": ref_meta["max_value"], "z": ""})
        results[scene["name"]] = {"ref": ref, "ref_meta": ref_meta, "strategies": {}}
        for k, strategy in enumerate(strategies):
            ladder, spent, spp = [], 0.0, 1
            while spp <= mode["max_spp"]:
                seed = 1000 * (k + 1) + int(round(math.log2(spp)))
                path = os.path.join(renders, "%s_%s_%d.exr" % (scene["name"], strategy, spp))
                stats = renderer.render(scene, strategy, spp, seed, path)
                img, var, nonfinite = load_image(path)
                m = measure(img, var, ref, ref_var)
                m.update(stats)
                m.update({"spp": spp, "seed": seed, "nonfinite": nonfinite, "path": path})
                if not mode["equal_time_renders"]:
                    m["image"] = img  # small: the image grid picks from the ladder
                ladder.append(m)
                spent += stats["render_s"]
                if not args.keep_renders:
                    os.remove(path)
                # The next render takes `step` times as long: stop before the budget is overrun.
                if spent + mode["step"] * stats["render_s"] > mode["budget"] * 1.2 and spp >= mode["min_spp"]:
                    break
                spp *= mode["step"]
            results[scene["name"]]["strategies"][strategy] = {"ladder": ladder}
            for m in ladder:
                rows.append(row_of(scene, strategy, "ladder", m, mode, floor))
        equal_time(renderer, scene, strategies, results[scene["name"]], ref, ref_var, renders, rows, mode, floor)
        print("  %-13s reference %6d spp (noise %.1e%s), %5.1f s" % (
            scene["name"], ref_meta["spp"], floor, ", cached" if ref_meta["cached"] else "",
            time.monotonic() - t0), flush=True)
    write_csv(os.path.join(out, "accuracy.csv"), rows)
    table, problems, notes = summarize(scenes, strategies, results, mode)
    summary_path = os.path.join(out, "accuracy_summary.md")
    header = ("# Speed against accuracy (%s mode)\n\n%dx%d px, independent sampler, %.1f s of render time per "
              "strategy and scene, %d cores, load average %s when it ended. Times are render seconds "
              "(the CLI's, without loading) to reach the relMSE, noise-corrected: the reference's own noise is "
              "subtracted (relMSE at budget too); `~` marks an extrapolation along slope -1 past the budget; "
              "n/a: the reference's noise is above the threshold. z: the image mean's deviation from the "
              "reference's in standard errors (worst channel).\n\n" % (
                  mode_name, mode["size"], mode["size"], mode["budget"], os.cpu_count(),
                  open("/proc/loadavg").read().split()[0]))
    with open(summary_path, "w") as f:
        f.write(header + table + "\n")
        if problems:
            f.write("\nProblems:\n\n" + "".join("- %s\n" % p for p in problems))
        if notes:
            f.write("\nNotes (heavy-tailed estimators can be this far off at low spp):\n\n" +
                    "".join("- %s\n" % p for p in notes))
    print()
    print(table)
    try:
        import matplotlib  # noqa: F401
        from charts import convergence_chart, equal_time_grid
        for scene in scenes:
            r = results[scene["name"]]
            convergence_chart(os.path.join(charts, "%s_convergence.png" % scene["name"]), scene, r, strategies,
                              THRESHOLDS, COLORS)
            equal_time_grid(os.path.join(charts, "%s_equal_time.png" % scene["name"]), scene, r, strategies)
        print("charts in %s" % charts)
    except ImportError as e:
        print("run_suite: no charts (%s): run with bench/.venv or install python3-matplotlib" % e, file=sys.stderr)
    if not args.keep_renders:
        shutil.rmtree(renders, ignore_errors=True)
    for p in notes:
        print("note: %s" % p)
    for p in problems:
        print("PROBLEM: %s" % p)
    print("results: %s, %s (%.0f s in all)" % (os.path.join(out, "accuracy.csv"), summary_path,
                                               time.monotonic() - started))
    return 1 if problems else 0


def row_of(scene, strategy, kind, m, mode, floor):
    px = mode["size"] * mode["size"]
    return {"scene": scene["name"], "strategy": strategy, "kind": kind, "spp": m["spp"], "seed": m["seed"],
            "size": mode["size"], "render_s": m["render_s"], "wall_s": m["wall_s"], "load_s": m["load_s"],
            "samples_per_s": px * m["spp"] / max(m["render_s"], 1e-9), "mpaths_s": m["mpaths_s"],
            "mrays_s": m["mrays_s"], "rays_per_path": m["rays_per_path"], "relmse": m["relmse"],
            "relmse_corrected": m["relmse"] - floor, "rmse": m["rmse"], "ref_noise_relmse": floor,
            "nonfinite": m["nonfinite"], "max_value": m["max_value"], "z": m["z"]}


def equal_time(renderer, scene, strategies, result, ref, ref_var, renders, rows, mode, floor):
    """Full mode: one more render per strategy at the spp its ladder says fits
    a common render time (a quarter of the budget), for the image grid. Quick
    mode: the ladder image nearest (log) to the longest time every strategy reached."""
    if not mode["equal_time_renders"]:
        common = min(max(m["render_s"] for m in result["strategies"][s]["ladder"]) for s in strategies)
        common = max(common, 1e-3)
        for strategy in strategies:
            ladder = result["strategies"][strategy]["ladder"]
            m = min(ladder, key=lambda m: abs(math.log(max(m["render_s"], 1e-4) / common)))
            result["strategies"][strategy]["equal_time"] = m
        return
    target = mode["budget"] / 4
    for strategy in strategies:
        ladder = result["strategies"][strategy]["ladder"]
        last = ladder[-1]
        per_spp = max(last["render_s"], 1e-4) / last["spp"]
        spp = max(1, int(round(target / per_spp)))
        path = os.path.join(renders, "%s_%s_equal.exr" % (scene["name"], strategy))
        stats = renderer.render(scene, strategy, spp, 424242, path)
        img, var, nonfinite = load_image(path)
        m = measure(img, var, ref, ref_var)
        m.update(stats)
        m.update({"spp": spp, "seed": 424242, "nonfinite": nonfinite, "image": img})
        result["strategies"][strategy]["equal_time"] = m
        rows.append(row_of(scene, strategy, "equal_time", m, mode, floor))


CSV_FIELDS = ["scene", "strategy", "kind", "spp", "seed", "size", "render_s", "wall_s", "load_s", "samples_per_s",
              "mpaths_s", "mrays_s", "rays_per_path", "relmse", "relmse_corrected", "rmse", "ref_noise_relmse",
              "nonfinite", "max_value", "z"]


def write_csv(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("%.6g" % v if isinstance(v, float) else v) for k, v in r.items()})


def fmt_time(t, measured):
    if t is None:
        return "never"
    s = ("%.3g s" % t) if t < 1000 else ("%.0f s" % t)
    return s if measured else "~" + s


def summarize(scenes, strategies, results, mode):
    lines = ["| scene | strategy | t(relMSE 1e-2) | t(relMSE 1e-3) | slope | relMSE at budget (spp) | z at budget, "
             "worst abs z (spp >= 16) | non-finite | max pixel | Mrays/s |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    problems, notes = [], []
    for scene in scenes:
        r = results[scene["name"]]
        floor = r["ref_meta"]["noise_relmse"]
        ref_max = r["ref_meta"]["max_value"]
        lines.append("| **%s** | reference: mis, %d spp | | | | noise %.1e | | %d | %.3g | |" % (
            scene["name"], r["ref_meta"]["spp"], floor, r["ref_meta"]["nonfinite"], ref_max))
        if scene.get("expect_black") and ref_max != 0:
            problems.append("%s/reference: light leak, max pixel %g (must be 0)" % (scene["name"], ref_max))
        if r["ref_meta"]["nonfinite"]:
            problems.append("%s/reference: %d non-finite samples" % (scene["name"], r["ref_meta"]["nonfinite"]))
        for strategy in strategies:
            ladder = r["strategies"][strategy]["ladder"]
            corrected = [(m["render_s"], max(m["relmse"] - floor, 0.0)) for m in ladder]
            slope = fit_slope([(m["spp"], m["relmse"]) for m in ladder], floor)
            nonfinite = sum(m["nonfinite"] for m in ladder)
            maxv = max(m["max_value"] for m in ladder)
            # z needs a variance estimate: skip the first few spp.
            zs = [m["z"] for m in ladder if m["spp"] >= 16] or [ladder[-1]["z"]]
            worst_z = max(abs(z) for z in zs)
            last = ladder[-1]
            black_expected = scene.get("delta_lights_only") and strategy == "bsdf"
            cells = []
            for th in THRESHOLDS:
                if black_expected:
                    cells.append("never (delta lights)")
                elif floor > th:
                    cells.append("n/a (reference noise)")
                else:
                    t, measured = time_to(corrected, th)
                    cells.append(fmt_time(t, measured))
            if scene.get("expect_black"):
                cells = ["black" if maxv == 0 else "LEAK"] * 2
            at_budget = last["relmse"] - floor
            lines.append("| | %s | %s | %s | %s | %s (%d) | %+.1f, %.1f | %d | %.3g | %.2f |" % (
                strategy, cells[0], cells[1], "%.2f" % slope if slope is not None else "-",
                "%.2e" % at_budget if at_budget > 0 or floor == 0 else "< noise", last["spp"], last["z"], worst_z,
                nonfinite, maxv,
                sum(m["mrays_s"] for m in ladder) / len(ladder)))
            if nonfinite:
                problems.append("%s/%s: %d non-finite samples" % (scene["name"], strategy, nonfinite))
            if not all(m["finite"] for m in ladder):
                problems.append("%s/%s: non-finite pixels" % (scene["name"], strategy))
            if scene.get("expect_black") and maxv != 0:
                problems.append("%s/%s: light leak, max pixel %g (must be 0)" % (scene["name"], strategy, maxv))
            if black_expected and maxv != 0:
                problems.append("%s/%s: bsdf must be black with delta lights only (max %g)" % (
                    scene["name"], strategy, maxv))
            if not black_expected and not scene.get("expect_black") and abs(last["z"]) > 6:
                notes.append("%s/%s: mean %.1f standard errors off the reference at %d spp (bias?)" % (
                    scene["name"], strategy, last["z"], last["spp"]))
    return "\n".join(lines), problems, notes


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=None, help="default $BENCH_OUT or BUILD/bench")
    ap.add_argument("--quick", action="store_true", default=os.environ.get("BENCH_QUICK", "0") not in ("", "0"))
    ap.add_argument("--scenes", default=None, help="comma-separated subset of the manifest")
    ap.add_argument("--strategies", default=None,
                    help="comma-separated: bsdf,light,mis,mis-power (default), mis-comp,mis-nocomp,light-sa,mis-sa,"
                         "light-tree,mis-tree")
    ap.add_argument("--manifest", default=None,
                    help="a manifest.json of other scenes (default BUILD/scenes/suite/manifest.json)")
    ap.add_argument("--budget", type=float, default=None, help="render seconds per scene and strategy")
    ap.add_argument("--size", type=int, default=None, help="image width = height")
    ap.add_argument("--threads", type=int, default=0, help="render threads (0: all cores)")
    ap.add_argument("--keep-renders", action="store_true", help="keep every ladder EXR in OUT/accuracy/renders")
    ap.add_argument("--no-venv", action="store_true", help="run in this interpreter (needs numpy)")
    args = ap.parse_args()
    ensure_environment(args)
    sys.path.insert(0, HERE)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
