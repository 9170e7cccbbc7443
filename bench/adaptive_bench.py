#!/usr/bin/env python3
"""Target-error (adaptive) rendering: issue 15's benchmarks.

Five parts, every Tessera render `tessera-worker render SCENE --strategy mis
--threads T` (default settings otherwise: Sobol sampler, 32x32 tiles), every
error a TRUE relMSE = mean over pixels and channels of (x - ref)^2 /
(ref^2 + 1e-2) against a converged reference, less the reference's own noise
(the same definition as bench/accuracy/run_suite.py, whose functions this
uses):

 1. error against time, uniform vs adaptive: every suite scene (but
    light_leak, black by design) and the Cornell box (cornell.glb), 64 x 64
    px (4 tiles of 32 x 32; quick: only the five scenes of part 3): uniform
    renders at 4, 8, ... spp up to the cap (1024 full, 256 quick) and adaptive
    renders at a ladder of --target-error values (3e-2, 1e-2, 3e-3, 1e-3,
    3e-4; --spp = the cap), each ladder stopping once its true relMSE is well
    below 1e-3. Per scene: the time to reach relMSE 1e-3, interpolated log-log
    in ladder order (`~`: extrapolated along slope -1 past the ladder), as
    the CLI's render wall time and as the process's CPU time (user + system:
    steadier than wall time when the machine is shared), the ratios
    uniform/adaptive, and how uneven the error is: the coefficient of
    variation of the per-tile (32 x 32) true relMSE of the uniform render at
    64 spp (CV >= 0.5: "uneven"; the issue asks >= 1.5x there), and the
    equal-error speedup t_uniform(E_a) / t_a at each adaptive render (the
    uniform ladder's time interpolated at that render's true error), taken
    at 1e-3: it does not depend on how sparse the target ladder is. Chart:
    OUT/adaptive/<scene>_error_vs_time.png (true relMSE against CPU time,
    log-log, both ladders, each adaptive point labelled with its target and
    mean spp). 1c: the ceiling, the most samples any allocation deciding per
    pixel, per 8x8 block (Tessera's decision unit) or per 32x32 tile could
    save for a mean relMSE knowing each pixel's variance (the reference's
    variance layer), mean(v) / mean(sqrt v)^2, beside the samples and CPU
    time the rule saved. `--size` renders parts 1-3 at another size (128:
    each 8x8 block covers a quarter of the scene it does at 64), `--tile`
    with another tile size.
 2. honesty of the estimate: every scene at 16, 32, 64, 128, 256 spp
    (uniform, Sobol, SEEDS seeds, the first shared with part 1): the ratio
    estimated / true relMSE, both averaged over the seeds. The estimate is
    the EXR attribute tessera:error_estimate (%.6g since main's 7bc628d; for
    older builds, which wrote six decimals, the CLI's "error X" line).
    Target 0.67x-1.5x. Control: the independent sampler at 256 spp (the
    half-film estimate treats passes as independent; Sobol's are not, and
    their sum converges faster than the estimate assumes).
 3. no bias from stopping: furnace, veach, sun_sky, many_lights,
    bad_geometry rendered adaptively with 8 seeds at the part-1 target whose
    mean spp was nearest 48; z per channel of the image mean of the
    seed-averaged image against the reference's: (mean_adaptive - mean_ref) /
    sqrt(SE_seeds^2 + SE_ref^2), SE_seeds from the spread across seeds,
    SE_ref from the reference's variance layer. Worst channel; |z| < 3
    expected. Also the worst per-tile t (7 degrees of freedom) and a control:
    uniform renders, the same seeds, at the power of 2 nearest the mean spp,
    the same statistic (heavy tails alone can push it past 3).
 4. against Mitsuba 3 at its best sampler (bench/mitsuba/compare.py's
    functions): the Cornell box and sun_sky_diffuse (the suite's sun_sky with
    its glossy sphere Lambertian, under the same sun-and-sky probe: Mitsuba 3
    has no Phong BSDF; gltf_to_mitsuba.py exports the probe as an envmap),
    256 x 256 (64 x 64 quick), Mitsuba llvm_ad_rgb with
    each sampler at 256 spp (64 quick); Mitsuba best = least process time x
    true relMSE (E_m, T_m: medians of 3 interleaved runs, 2 quick). Tessera
    with --target-error first E_m, then scaled by E_m / E_t while its true
    error is not within [0.67, 1.15] x E_m (at most 3 tries); its process
    time T_t and true error E_t (median of the runs, interleaved with
    Mitsuba's) and uniform Tessera at 256 spp: T_t E_t / (T_m E_m) (the
    issue's target: <= 0.5), in wall time and in CPU time.
    Each renderer against its own converged reference (compare.py's, cached
    in OUT/refs under compare.py's keys: a reference `make bench` part 2 made
    is reused); their converged means must agree within 1% (else the table
    says the two did not render the same scene).
 5. outputs: OUT/adaptive_summary.md (the tables, also printed),
    OUT/adaptive.csv (every render), OUT/adaptive/*.png.

References for parts 1-3: one per scene, independent sampler, mis, with a
variance layer (an unbiased estimate of the reference's own noise, which is
subtracted), at least REF_MIN spp (4096 full: its noise is 1/16 of a 256-spp
render's) and more while it fits REF_CAP seconds, cached in
OUT/adaptive_refs/ under a key of the scene, probe, size and worker binary.

usage: adaptive_bench.py [--build BUILD] [--out OUT] [--quick] [--threads 2]
                         [--scenes a,b] [--parts 1,2,3,4] [--size PX] [--tile PX]
                         [--skip-mitsuba] [--no-venv]

Runs in bench/.venv (numpy, matplotlib, mitsuba), re-executing itself there;
with BENCH_SKIP_MITSUBA=1 or --skip-mitsuba part 4 is left out (and without
the venv, numpy from the system and no charts). Full mode: about 20 minutes on
2 cores with cached references (part 1 about 4, part 4 about 7 per scene);
the first run renders them: ~4 minutes for parts 1-3 (~10 at --size 128)
and, unless `make bench` part 2 left compare.py's in OUT/refs, ~10 minutes
for the Cornell box's two 256 x 256 references and ~2 for sun_sky_diffuse's.
Quick: about 3 minutes.

The worker can be any build: `--build DIR` needs DIR/bin/tessera-worker,
DIR/lib/libtessera_image_io.so (probes) and DIR/scenes/ (made by the build).
"""
import argparse
import csv
import hashlib
import json
import math
import os
import re
import resource
import subprocess
import sys
import time

BENCH = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(BENCH)
VENV_PY = os.path.join(BENCH, ".venv", "bin", "python")
sys.path.insert(0, os.path.join(BENCH, "accuracy"))
sys.path.insert(0, os.path.join(BENCH, "mitsuba"))

EPS = 1e-2
THRESHOLD = 1e-3
UNEVEN_CV = 0.5
BIAS_SCENES = ["furnace", "veach", "sun_sky", "many_lights", "bad_geometry"]
HONESTY_SPP = [16, 32, 64, 128, 256]
MODES = {
    "full": {"size": 64, "cap": 1024, "targets": [3e-2, 1e-2, 3e-3, 1e-3, 3e-4], "stop_below": 2e-4,
             "seeds": 4, "bias_seeds": 8, "ref_min": 4096, "ref_max": 16384, "ref_cap": 20.0,
             "m_size": 256, "m_spp": 256, "m_ref_spp": 2048, "m_pass_spp": 256, "repeat": 3},
    # Quick: the five bias scenes only, cap 256, smaller references.
    "quick": {"size": 64, "cap": 256, "targets": [3e-2, 1e-2, 3e-3, 1e-3], "stop_below": 3e-4,
              "seeds": 2, "bias_seeds": 6, "ref_min": 1024, "ref_max": 2048, "ref_cap": 4.0,
              "scenes": BIAS_SCENES,
              "m_size": 64, "m_spp": 64, "m_ref_spp": 1024, "m_pass_spp": 128, "repeat": 2},
}
STOP_RE = re.compile(r"stopped by (\w+): estimated relMSE ([0-9.eE+-]+|nan|inf), ([0-9.]+) samples per pixel")
ERROR_RE = re.compile(r"  error ([0-9.eE+-]+)")


def log(msg=""):
    print(msg, flush=True)


def ensure_environment(args):
    """Re-executes in bench/.venv unless that is impossible or unwanted."""
    if args.no_venv or os.environ.get("TESSERA_ADAPTIVE_IN_VENV") == "1":
        return
    if os.path.realpath(sys.prefix) == os.path.realpath(os.path.join(BENCH, ".venv")):
        return
    if os.path.exists(VENV_PY) and subprocess.call([VENV_PY, "-c", "import numpy, matplotlib"],
                                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) == 0:
        os.environ["TESSERA_ADAPTIVE_IN_VENV"] = "1"
        os.execv(VENV_PY, [VENV_PY, os.path.abspath(__file__)] + sys.argv[1:])
    log("adaptive_bench: bench/.venv unavailable; using %s (no Mitsuba part, maybe no charts)" % sys.executable)
    args.skip_mitsuba = True


# -- Tessera renders ----------------------------------------------------------
class Worker:
    def __init__(self, binary, size, threads, scratch, tile=None):
        self.binary, self.size, self.threads, self.scratch = binary, size, threads, scratch
        self.tile = tile

    def render(self, scene, spp, seed, target=None, sampler="sobol", size=None, out=None):
        """One render; returns timings, the image, the estimate and (adaptive) the stop line."""
        from run_suite import SUMMARY_RE
        from exr import read_exr
        import numpy as np
        size = size or self.size
        out = out or os.path.join(self.scratch, "render.exr")
        cmd = [self.binary, "render", scene["path"]]
        if scene.get("probe_path"):
            cmd += ["--probe", scene["probe_path"]]
        cmd += ["--width", str(size), "--height", str(size), "--spp", str(spp), "--seed", str(seed),
                "--sampler", sampler, "--strategy", "mis", "-o", out]
        if self.threads:
            cmd += ["--threads", str(self.threads)]
        if self.tile:
            cmd += ["--tile", str(self.tile)]
        if target is not None:
            cmd += ["--target-error", "%g" % target]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if p.returncode != 0:
            raise RuntimeError("%s failed (%d): %s" % (" ".join(cmd), p.returncode, p.stderr.strip()[-800:]))
        m = SUMMARY_RE.search(p.stderr)
        if not m:
            raise RuntimeError("no summary line from %s: %s" % (" ".join(cmd), p.stderr[-500:]))
        planes, attrs = read_exr(out)
        img = np.stack([planes["R"], planes["G"], planes["B"]], axis=-1).astype(np.float64)
        attr = attrs.get("tessera:error_estimate", "nan")
        est_attr = float(attr)
        errors = ERROR_RE.findall(p.stderr)
        stop = STOP_RE.search(p.stderr)
        estimate = est_attr
        # Builds before 7bc628d wrote the attribute with std::to_string (six
        # decimals: 1.4e-5 reads 0.000014): then the CLI's %.3g line is better.
        if re.fullmatch(r"\d+\.\d{6}", attr) and est_attr < 0.1:
            if stop:
                estimate = float(stop.group(2))
            elif errors:
                estimate = float(errors[-1])
        if "samples" in planes:
            mean_spp = float(planes["samples"].astype(np.float64).mean())
        else:
            mean_spp = float(spp)
        return {"wall_s": wall, "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
                "render_s": float(m.group(5)), "load_s": float(m.group(6)), "image": img,
                "estimate": estimate, "estimate_attr": est_attr,
                "stop_reason": attrs.get("tessera:stop_reason", stop.group(1) if stop else ""),
                "mean_spp": mean_spp, "samples": planes.get("samples")}


def true_relmse(img, ref, ref_var):
    """(noise-corrected relMSE, raw relMSE, per-pixel corrected relMSE averaged over channels)."""
    per = ((img - ref) ** 2 - ref_var) / (ref * ref + EPS)
    raw = float(((img - ref) ** 2 / (ref * ref + EPS)).mean())
    return float(per.mean()), raw, per.mean(axis=2)


def tile_cv(per_pixel, tile=32):
    import numpy as np
    h, w = per_pixel.shape
    vals = [per_pixel[y:y + tile, x:x + tile].mean() for y in range(0, h, tile) for x in range(0, w, tile)]
    vals = np.maximum(np.array(vals), 0.0)
    return float(vals.std() / vals.mean()) if vals.mean() > 0 else 0.0, len(vals)


def tile_errors(per_pixel, tile=32):
    import numpy as np
    h, w = per_pixel.shape
    return np.array([per_pixel[y:y + tile, x:x + tile].mean() for y in range(0, h, tile) for x in range(0, w, tile)])


def reference(worker, scene, mode, refs_dir):
    """An independent-sampler mis reference with a variance layer (run_suite's
    renderer and noise measure): at least ref_min spp, more (up to ref_max,
    powers of 2) while it fits ref_cap seconds; cached."""
    from run_suite import Renderer, load_image, reference_noise, sha256_file
    renderer = Renderer(worker.binary, worker.size, worker.threads)
    key_src = json.dumps({"scene": sha256_file(scene["path"]),
                          "probe": sha256_file(scene["probe_path"]) if scene.get("probe_path") else None,
                          "size": worker.size, "worker": sha256_file(worker.binary), "min": mode["ref_min"],
                          "max": mode["ref_max"], "cap": mode["ref_cap"], "version": 1}, sort_keys=True)
    key = hashlib.sha256(key_src.encode()).hexdigest()[:16]
    base = os.path.join(refs_dir, "%s_%dpx_%s" % (scene["name"], worker.size, key))
    if os.path.exists(base + ".json") and os.path.exists(base + ".exr"):
        meta = json.load(open(base + ".json"))
        ref, var, _ = load_image(base + ".exr")
        meta["cached"] = True
        return ref, var, meta
    seed = 7340033
    pilot = 16
    stats = renderer.render(scene, "mis", pilot, seed, base + ".pilot.exr")
    os.remove(base + ".pilot.exr")
    per_spp = max(stats["render_s"], 1e-4) / pilot
    spp = mode["ref_min"]
    while spp * 2 <= mode["ref_max"] and spp * 2 * per_spp <= mode["ref_cap"]:
        spp *= 2
    stats = renderer.render(scene, "mis", spp, seed, base + ".exr")
    ref, var, _ = load_image(base + ".exr")
    meta = {"scene": scene["name"], "spp": spp, "seed": seed, "render_s": stats["render_s"],
            "noise_relmse": reference_noise(ref, var), "mean": float(ref.mean())}
    json.dump(meta, open(base + ".json", "w"), indent=1)
    meta["cached"] = False
    return ref, var, meta


# -- part 1 -------------------------------------------------------------------
def ladders(worker, scene, ref, ref_var, mode, rows):
    uniform, adaptive = [], []
    spp = 4
    while spp <= mode["cap"]:
        r = worker.render(scene, spp, 1)
        r["relmse"], r["relmse_raw"], per = true_relmse(r["image"], ref, ref_var)
        if spp == 64:
            r["cv"], r["tiles"] = tile_cv(per)
            te = tile_errors(per)
            r["max_over_mean"] = float(te.max() / te.mean()) if te.mean() > 0 else float("nan")
        r["worst_tile"] = float(tile_errors(per).max())
        r.update(spp=spp, seed=1)
        uniform.append(r)
        rows.append(row(scene, "1-uniform", r, mode))
        if r["relmse"] < mode["stop_below"] and spp >= max(HONESTY_SPP) and spp >= 64:
            break
        spp *= 2
    for target in mode["targets"]:
        r = worker.render(scene, mode["cap"], 1, target=target)
        r["relmse"], r["relmse_raw"], per = true_relmse(r["image"], ref, ref_var)
        r["worst_tile"] = float(tile_errors(per).max())
        r.update(spp=mode["cap"], seed=1, target=target)
        adaptive.append(r)
        rows.append(row(scene, "1-adaptive", r, mode))
        if r["relmse"] < mode["stop_below"]:
            break
    return uniform, adaptive


def allocation_ceiling(ref, ref_var, units=(1, 8, 32)):
    """The most samples any allocation could save for a mean relMSE, per decision unit size.

    With v the relative variance of a pixel's samples (the reference's variance
    of its mean, up to a constant, over ref^2 + EPS, averaged over channels)
    and equal cost per sample, a mean relMSE E takes mean(v)/E samples a pixel
    uniform, and mean(sqrt(v_u))^2/E with n_u in proportion to sqrt(v_u) in each
    unit u (v_u its pixels' mean): the ratio of the two is the ceiling."""
    import numpy as np
    v = (np.maximum(ref_var, 0.0) / (ref * ref + EPS)).mean(axis=2)
    out = {}
    for b in units:
        h, w = (v.shape[0] // b) * b, (v.shape[1] // b) * b
        vb = v[:h, :w].reshape(h // b, b, w // b, b).mean(axis=(1, 3))
        root = float(np.sqrt(vb).mean())
        out[b] = float(vb.mean()) / (root * root) if root > 0 else float("nan")
    return out


def time_to(points, key, metric="relmse"):
    from run_suite import time_to as tt
    # In ladder order (spp up, target down), not sorted by time: on a loaded
    # machine a bigger render can take less wall time than a smaller one.
    pts = [(p[key], max(p[metric], 1e-300)) for p in points]
    return tt(pts, THRESHOLD)


def equal_error_speedup(uniform, adaptive, key):
    """t_uniform(E_a) / t_a at every adaptive point (the uniform time at the
    adaptive render's true error, interpolated on the denser uniform ladder),
    and its value at relMSE 1e-3 (log-log between the two adaptive points
    around it, else the nearest): independent of how sparse the target ladder is."""
    from run_suite import time_to as tt
    upts = [(r[key], max(r["relmse"], 1e-300)) for r in uniform]
    pts = []
    for a in adaptive:
        if a["relmse"] <= 0 or a[key] <= 0:
            continue
        t_u, measured = tt(upts, a["relmse"])
        if t_u and measured and upts[0][1] > a["relmse"]:
            pts.append((a["relmse"], t_u / a[key]))
    if not pts:
        return None, []
    pts.sort()
    for (e0, s0), (e1, s1) in zip(pts, pts[1:]):
        if e0 <= THRESHOLD <= e1:
            f = (math.log(THRESHOLD) - math.log(e0)) / (math.log(e1) - math.log(e0)) if e1 > e0 else 0.0
            return math.exp(math.log(s0) + f * (math.log(s1) - math.log(s0))), pts
    near = min(pts, key=lambda p: abs(math.log(p[0] / THRESHOLD)))
    return near[1], pts


# -- part 2 -------------------------------------------------------------------
def honesty(worker, scene, ref, ref_var, mode, uniform, rows):
    import numpy as np
    out = {}
    for spp in HONESTY_SPP:
        ests, trues = [], []
        for seed in range(1, mode["seeds"] + 1):
            r = next((u for u in uniform if u["spp"] == spp and u["seed"] == seed), None)
            if r is None:
                r = worker.render(scene, spp, seed)
                r["relmse"], r["relmse_raw"], _ = true_relmse(r["image"], ref, ref_var)
                r.update(spp=spp, seed=seed)
                rows.append(row(scene, "2-honesty", r, mode))
            ests.append(r["estimate"])
            trues.append(r["relmse"])
        out[spp] = ratio_stats(ests, trues)
    # Control: the independent sampler at the highest spp (its passes are
    # independent, as the half-film estimate assumes; Sobol's are not).
    spp = max(HONESTY_SPP)
    ests, trues = [], []
    for seed in range(1, mode["seeds"] + 1):
        r = worker.render(scene, spp, seed, sampler="independent")
        r["relmse"], r["relmse_raw"], _ = true_relmse(r["image"], ref, ref_var)
        r.update(spp=spp, seed=seed)
        rows.append(row(scene, "2-honesty-independent", r, mode))
        ests.append(r["estimate"])
        trues.append(r["relmse"])
    out["independent"] = ratio_stats(ests, trues)
    return out


def ratio_stats(ests, trues):
    import numpy as np
    est, tru = float(np.mean(ests)), float(np.mean(trues))
    per_seed = [e / t for e, t in zip(ests, trues) if t > 0]
    return {"estimate": est, "true": tru, "ratio": est / tru if tru > 0 else float("nan"),
            "lo": min(per_seed) if per_seed else float("nan"), "hi": max(per_seed) if per_seed else float("nan")}


# -- part 3 -------------------------------------------------------------------
def bias(worker, scene, ref, ref_var, target, mode, rows):
    import numpy as np
    n_px = ref.shape[0] * ref.shape[1]
    means, spps, imgs = [], [], []
    for seed in range(101, 101 + mode["bias_seeds"]):
        r = worker.render(scene, mode["cap"], seed, target=target)
        r["relmse"], r["relmse_raw"], _ = true_relmse(r["image"], ref, ref_var)
        r.update(spp=mode["cap"], seed=seed, target=target)
        rows.append(row(scene, "3-bias", r, mode))
        means.append(r["image"].reshape(-1, 3).mean(0))
        spps.append(r["mean_spp"])
        imgs.append(r["image"])
    z, worst, rel, tile_t = mean_z(means, imgs, ref, ref_var)
    # Control: uniform renders, same seeds, at the power of 2 nearest the
    # adaptive mean spp: heavy tails pull a few renders' mean low and their
    # spread under-estimates the SE without any stopping at all.
    cspp = 2 ** int(round(math.log2(max(np.mean(spps), 1.0))))
    cmeans, cimgs = [], []
    for seed in range(101, 101 + mode["bias_seeds"]):
        r = worker.render(scene, cspp, seed)
        r["relmse"], r["relmse_raw"], _ = true_relmse(r["image"], ref, ref_var)
        r.update(spp=cspp, seed=seed)
        rows.append(row(scene, "3-bias-uniform-control", r, mode))
        cmeans.append(r["image"].reshape(-1, 3).mean(0))
        cimgs.append(r["image"])
    cz, cworst, _, _ = mean_z(cmeans, cimgs, ref, ref_var)
    return {"target": target, "seeds": len(means), "mean_spp": float(np.mean(spps)), "z": z.tolist(),
            "worst_z": float(z[worst]), "worst_channel": "RGB"[worst], "rel_diff": rel, "tile_worst_t": tile_t,
            "control_spp": cspp, "control_z": float(cz[cworst])}


def mean_z(means, imgs, ref, ref_var):
    import numpy as np
    n_px = ref.shape[0] * ref.shape[1]
    means = np.array(means)
    k = len(means)
    se_seeds = means.std(0, ddof=1) / math.sqrt(k)
    se_ref = np.sqrt(ref_var.reshape(-1, 3).sum(0)) / n_px
    ref_mean = ref.reshape(-1, 3).mean(0)
    z = (means.mean(0) - ref_mean) / np.sqrt(se_seeds ** 2 + se_ref ** 2)
    worst = int(np.argmax(np.abs(z)))
    # Per 32x32 tile too (a t statistic with k-1 degrees of freedom: looser).
    stack = np.array(imgs)
    h, w = ref.shape[:2]
    tz = []
    for y in range(0, h, 32):
        for x in range(0, w, 32):
            tm = stack[:, y:y + 32, x:x + 32].reshape(k, -1, 3).mean(1)
            rv = ref_var[y:y + 32, x:x + 32].reshape(-1, 3)
            se = np.sqrt(tm.std(0, ddof=1) ** 2 / k + rv.sum(0) / rv.shape[0] ** 2)
            d = tm.mean(0) - ref[y:y + 32, x:x + 32].reshape(-1, 3).mean(0)
            tz.extend(list(np.where(se > 0, d / np.where(se > 0, se, 1), 0.0)))
    return (z, worst, float(((means.mean(0) - ref_mean) / ref_mean)[worst]),
            float(max(tz, key=abs)) if tz else 0.0)


# -- part 4 -------------------------------------------------------------------
def diffuse_sun_sky(build, out):
    """The suite's sun_sky with its glossy sphere made Lambertian (its Phong
    lobe has no Mitsuba 3 BSDF; its base colour stays, kd 0.8): a sun-and-sky
    scene both renderers can render alike. Written to OUT/mitsuba_work."""
    suite = os.path.join(build, "scenes", "suite")
    doc = json.load(open(os.path.join(suite, "sun_sky.gltf")))
    for m in doc.get("materials", []):
        m.pop("extras", None)
    path = os.path.join(out, "mitsuba_work", "sun_sky_diffuse.gltf")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(doc, f)
    return {"name": "sun_sky_diffuse", "gltf": path, "probe": os.path.join(suite, "sun_sky.hdr")}


def mitsuba_part(a, mode, worker, rows, build, out, scene):
    import numpy as np
    import compare as C
    import gltf_to_mitsuba
    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    notes = []
    name, gltf, probe = scene["name"], scene["gltf"], scene.get("probe")
    size, spp, repeat = mode["m_size"], mode["m_spp"], mode["repeat"]
    scratch = os.path.join(out, "mitsuba_work")
    refs = os.path.join(out, "refs")
    os.makedirs(refs, exist_ok=True)
    xml_dir = os.path.join(scratch, name)
    gltf_to_mitsuba.export(gltf, xml_dir, size, size, spp, probe=probe)
    xml = os.path.join(xml_dir, "scene.xml")
    env = dict(os.environ)
    llvm = env.get("DRJIT_LIBLLVM_PATH") or C.find_libllvm()
    if llvm:
        env["DRJIT_LIBLLVM_PATH"] = llvm
    variant = "llvm_ad_rgb"
    t = C.Tessera(worker.binary, gltf, size, size, "balance", probe)
    m = C.Mitsuba(xml, size, size, variant, env)
    digest = C.file_digest(gltf) + (C.file_digest(probe) if probe else "")
    # compare.py's keys; a bigger reference already there (make bench part 2: 4096 spp) is used.
    ref_spp = mode["m_ref_spp"]
    for cand in (4096, 8192):
        k = "%s_%s_%dx%d_%d_%d" % (name, digest, size, size, cand, mode["m_pass_spp"])
        if cand > ref_spp and all(os.path.exists(os.path.join(refs, p % k)) for p in
                                  ("tessera_%s_balance.exr", "mitsuba_%s_" + variant + ".exr")):
            ref_spp = cand
    key = "%s_%s_%dx%d_%d_%d" % (name, digest, size, size, ref_spp, mode["m_pass_spp"])
    t0 = time.perf_counter()
    t_ref, t_var, t_meta = C.tessera_reference(t, refs, "tessera_%s_balance" % key, ref_spp, mode["m_pass_spp"], True)
    m_ref, m_var, m_meta = C.mitsuba_reference(m, refs, "mitsuba_%s_%s" % (key, variant), ref_spp,
                                               mode["m_pass_spp"], True)
    log("  references: %d spp each (%.0f s)" % (ref_spp, time.perf_counter() - t0))
    samplers = ["independent", "stratified", "multijitter", "orthogonal", "ldsampler"]
    res = {s: {"times": [], "cpu": []} for s in samplers}
    tess = {"uniform": {"times": [], "cpu": []}, "adaptive": {"times": [], "cpu": []}}
    tries = []

    def err_t(path):
        img = C.read_exr(path)
        return max(C.relmse(img, t_ref) - C.ref_noise(t_var, t_ref), 0.0)

    def tessera_run(kind, target=None):
        path = os.path.join(scratch, "tessera_%s.exr" % kind)
        cmd = [worker.binary, "render", gltf, "--width", str(size), "--height", str(size), "--spp",
               str(spp if target is None else 1024), "--seed", "0", "--strategy", "mis", "-o", path]
        if probe:
            cmd += ["--probe", probe]
        if worker.threads:
            cmd += ["--threads", str(worker.threads)]
        if target is not None:
            cmd += ["--target-error", "%g" % target]
        p, wall, cpu = C.run_timed(cmd)
        if p.returncode != 0:
            raise RuntimeError("tessera-worker failed: %s" % p.stderr[-800:])
        stop = STOP_RE.search(p.stderr)
        return wall, cpu, err_t(path), float(stop.group(3)) if stop else float(spp)

    for rep in range(repeat):
        for s in samplers:
            path = os.path.join(scratch, "mitsuba_%s.exr" % s)
            info = m.render(path, spp, 0, sampler=s)
            res[s]["times"].append(info["process_s"])
            res[s]["cpu"].append(info["cpu_s"])
            res[s]["spp"] = info["actual_spp"]
            res[s]["relmse"] = max(C.relmse(C.read_exr(path), m_ref) - C.ref_noise(m_var, m_ref), 0.0)
            log("  rep %d mitsuba %-12s %4d spp  %6.2f s  relMSE %.3e" % (rep + 1, s, info["actual_spp"],
                                                                       info["process_s"], res[s]["relmse"]))
        wall, cpu, e, _ = tessera_run("uniform")
        tess["uniform"]["times"].append(wall)
        tess["uniform"]["cpu"].append(cpu)
        tess["uniform"]["relmse"] = e
        log("  rep %d tessera uniform %d spp  %6.2f s  relMSE %.3e" % (rep + 1, spp, wall, e))
        if rep == 0:
            best = min(samplers, key=lambda s: res[s]["times"][0] * res[s]["relmse"])
            e_m = res[best]["relmse"]
            target = e_m
            for k in range(3):
                wall, cpu, e, mean_spp = tessera_run("adaptive", target)
                tries.append({"target": target, "wall": wall, "cpu": cpu, "relmse": e, "mean_spp": mean_spp})
                log("  rep 1 tessera --target-error %.3g: %6.2f s  relMSE %.3e (E_m %.3e), %.1f spp mean" % (
                    target, wall, e, e_m, mean_spp))
                # About E_m: not above it by more than 15%, nor below two thirds of it.
                if 0.67 * e_m <= e <= 1.15 * e_m or e <= 0:
                    break
                target = target * e_m / e * (0.95 if e > e_m else 1.0)
            fit = [x for x in tries if x["relmse"] <= 1.15 * e_m]
            chosen = (min(fit, key=lambda x: abs(math.log(max(x["relmse"], 1e-300) / e_m))) if fit else
                      min(tries, key=lambda x: x["relmse"]))
            tess["adaptive"].update(target=chosen["target"], relmse=chosen["relmse"], mean_spp=chosen["mean_spp"])
            tess["adaptive"]["times"].append(chosen["wall"])
            tess["adaptive"]["cpu"].append(chosen["cpu"])
        else:
            wall, cpu, e, mean_spp = tessera_run("adaptive", tess["adaptive"]["target"])
            tess["adaptive"]["times"].append(wall)
            tess["adaptive"]["cpu"].append(cpu)
            log("  rep %d tessera --target-error %.3g: %6.2f s  relMSE %.3e" % (rep + 1, tess["adaptive"]["target"],
                                                                             wall, e))
    for d in list(res.values()) + list(tess.values()):
        d["time"] = float(np.median(d["times"]))
        d["cpu_time"] = float(np.median(d["cpu"]))
    best = min(samplers, key=lambda s: res[s]["time"] * res[s]["relmse"])
    T_m, E_m = res[best]["time"], res[best]["relmse"]
    for s in samplers:
        rows.append({"part": "4-mitsuba", "scene": name, "kind": "mitsuba %s %s" % (variant, s),
                     "size": size, "spp": res[s]["spp"], "wall_s": res[s]["time"], "cpu_s": res[s]["cpu_time"], "relmse": res[s]["relmse"],
                     "note": "best" if s == best else "", "ref_spp": m_meta["spp"]})
    for kind in ("uniform", "adaptive"):
        d = tess[kind]
        rows.append({"part": "4-mitsuba", "scene": name, "kind": "tessera %s" % kind, "size": size,
                     "spp": spp if kind == "uniform" else 1024, "target": d.get("target", ""),
                     "mean_spp": d.get("mean_spp", spp), "wall_s": d["time"], "cpu_s": d["cpu_time"], "relmse": d["relmse"],
                     "ref_spp": t_meta["spp"]})
    means_pct = float(100 * (t_ref.mean() - m_ref.mean()) / m_ref.mean())
    if abs(means_pct) > C.AGREEMENT_PCT:
        notes.append("the converged means differ by %+.2f%%, more than %.0f%%: the two renderers do not render the "
                     "same scene, and the ratios below compare different things" % (means_pct, C.AGREEMENT_PCT))
    return {"name": name, "samplers": res, "best": best, "T_m": T_m, "E_m": E_m, "C_m": res[best]["cpu_time"], "tess": tess, "tries": tries, "size": size,
            "spp": spp, "ref_spp": ref_spp, "notes": notes, "t_ref_noise": C.ref_noise(t_var, t_ref),
            "m_ref_noise": C.ref_noise(m_var, m_ref),
            "means_pct": means_pct}


def mitsuba_table(mr, mode):
    """Part 4's table of one scene (mitsuba_part's result)."""
    T_m, E_m = mr["T_m"], mr["E_m"]
    md = ["## 4. Against Mitsuba 3 llvm_ad_rgb at its best sampler: %s %dx%d" % (mr["name"], mr["size"], mr["size"]),
           "", "Whole-process wall times, medians of %d interleaved runs; true relMSE against each renderer's "
           "own %d-spp reference (noise %.1e Tessera, %.1e Mitsuba, subtracted); converged means differ by "
           "%+.3f%%." % (mode["repeat"], mr["ref_spp"], mr["t_ref_noise"], mr["m_ref_noise"], mr["means_pct"]),
           "", "| renderer | spp | wall s (runs) | CPU s | true relMSE | wall x relMSE | / Mitsuba best "
           "(wall) | (CPU) |", "|---|---|---|---|---|---|---|---|"]
    C_m = mr["C_m"]
    for s, d in mr["samplers"].items():
        md.append("| Mitsuba %s%s | %d | %.2f (%s) | %.2f | %.3e | %.3e | %.2f | %.2f |" % (
            s, " (**best**)" if s == mr["best"] else "", d["spp"], d["time"],
            ", ".join("%.2f" % x for x in d["times"]), d["cpu_time"], d["relmse"], d["time"] * d["relmse"],
            d["time"] * d["relmse"] / (T_m * E_m), d["cpu_time"] * d["relmse"] / (C_m * E_m)))
    u, ad = mr["tess"]["uniform"], mr["tess"]["adaptive"]
    md.append("| Tessera uniform | %d | %.2f (%s) | %.2f | %.3e | %.3e | %.2f | %.2f |" % (
        mr["spp"], u["time"], ", ".join("%.2f" % x for x in u["times"]), u["cpu_time"], u["relmse"],
        u["time"] * u["relmse"], u["time"] * u["relmse"] / (T_m * E_m),
        u["cpu_time"] * u["relmse"] / (C_m * E_m)))
    md.append("| Tessera --target-error %.3g | %.1f mean (cap 1024) | %.2f (%s) | %.2f | %.3e | %.3e | **%.2f** | "
              "%.2f |" % (ad["target"], ad["mean_spp"], ad["time"], ", ".join("%.2f" % x for x in ad["times"]),
                          ad["cpu_time"], ad["relmse"], ad["time"] * ad["relmse"],
                          ad["time"] * ad["relmse"] / (T_m * E_m), ad["cpu_time"] * ad["relmse"] / (C_m * E_m)))
    md += ["", "Target-error tries: " + "; ".join("%.3g -> %.3e in %.2f s (%.1f spp)" % (
        t["target"], t["relmse"], t["wall"], t["mean_spp"]) for t in mr["tries"]),
           "", "T_t E_t / (T_m E_m) = %.2f (issue target <= 0.5: %s); uniform %d spp: %.2f." % (
               ad["time"] * ad["relmse"] / (T_m * E_m),
               "met" if ad["time"] * ad["relmse"] / (T_m * E_m) <= 0.5 else "NOT met", mr["spp"],
               u["time"] * u["relmse"] / (T_m * E_m))]
    md += [""] + ["- " + n for n in mr["notes"]]
    md.append("")
    return md


# -- output -------------------------------------------------------------------
CSV_FIELDS = ["part", "scene", "kind", "size", "spp", "seed", "target", "mean_spp", "stop_reason", "render_s", "wall_s",
              "cpu_s", "relmse", "relmse_raw", "worst_tile", "estimate", "estimate_attr", "ref_spp", "ref_noise", "note"]


def row(scene, part, r, mode):
    return {"part": part, "scene": scene["name"], "kind": "adaptive" if r.get("target") else "uniform",
            "size": mode["size"], "spp": r["spp"], "seed": r["seed"], "target": r.get("target", ""),
            "mean_spp": r["mean_spp"], "stop_reason": r["stop_reason"], "render_s": r["render_s"],
            "wall_s": r["wall_s"], "cpu_s": r["cpu_s"], "relmse": r["relmse"], "relmse_raw": r["relmse_raw"],
            "worst_tile": r.get("worst_tile", ""),
            "estimate": r["estimate"], "estimate_attr": r["estimate_attr"], "ref_spp": scene.get("ref_spp", ""),
            "ref_noise": scene.get("ref_noise", "")}


def write_csv(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("%.6g" % v if isinstance(v, float) else v) for k, v in r.items()})


def chart(path, name, uniform, adaptive, floor):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.6), dpi=110)
    key = "cpu_s"
    for pts, label, color in ((uniform, "uniform (spp 4, 8, ...)", "#1f77b4"),
                              (adaptive, "adaptive (--target-error)", "#d62728")):
        p = [(r[key], r["relmse"]) for r in pts if r[key] > 0 and r["relmse"] > 0]
        if p:
            ax.loglog(*zip(*p), "o-", color=color, label=label, markersize=4)
    for r in adaptive:
        if r[key] > 0 and r["relmse"] > 0:
            ax.annotate("%g\n%.0f spp" % (r["target"], r["mean_spp"]), (r[key], r["relmse"]), fontsize=6,
                        color="#d62728", xytext=(3, 3), textcoords="offset points")
    ax.axhline(THRESHOLD, color="0.7", linewidth=0.8)
    if floor > 0:
        ax.axhline(floor, color="0.3", linestyle=":", linewidth=1, label="reference noise (subtracted)")
    ax.set_xlabel("CPU time of the process, s (user + system)")
    ax.set_ylabel("true relMSE (reference noise subtracted)")
    ax.set_title("%s: error against time, uniform vs adaptive" % name)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def fmt_t(t, measured):
    if t is None:
        return "never"
    return ("%.3g s" % t) if measured else ("~%.3g s" % t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=None, help="default $BENCH_OUT or BUILD/bench")
    ap.add_argument("--quick", action="store_true", default=os.environ.get("BENCH_QUICK", "0") not in ("", "0"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--scenes", default=None, help="comma-separated subset (suite names and cornell)")
    ap.add_argument("--skip-mitsuba", action="store_true", default=os.environ.get("BENCH_SKIP_MITSUBA", "0") == "1")
    ap.add_argument("--parts", default="1,2,3,4")
    ap.add_argument("--tile", type=int, default=None, help="tessera-worker --tile (default: the worker's, 32)")
    ap.add_argument("--size", type=int, default=None, help="image side for parts 1-3 (default 64)")
    ap.add_argument("--no-venv", action="store_true")
    a = ap.parse_args()
    ensure_environment(a)
    import numpy as np  # noqa: F401
    mode_name = "quick" if a.quick else "full"
    mode = dict(MODES[mode_name])
    if a.size:
        mode["size"] = a.size
    parts = set(a.parts.split(","))
    build = os.path.abspath(a.build)
    out = os.path.abspath(a.out or os.environ.get("BENCH_OUT") or os.path.join(build, "bench"))
    binary = os.path.join(build, "bin", "tessera-worker")
    suite = os.path.join(build, "scenes", "suite")
    for f in (binary, os.path.join(suite, "manifest.json"), os.path.join(build, "scenes", "cornell.glb")):
        if not os.path.exists(f):
            log("adaptive_bench: missing %s (build first)" % f)
            return 2
    charts = os.path.join(out, "adaptive")
    scratch = os.path.join(charts, "work")
    refs_dir = os.path.join(out, "adaptive_refs")
    for d in (charts, scratch, refs_dir):
        os.makedirs(d, exist_ok=True)
    scenes = []
    skipped = []
    for s in json.load(open(os.path.join(suite, "manifest.json")))["scenes"]:
        if s.get("expect_black"):
            skipped.append("%s (black by design: every relMSE is 0)" % s["name"])
            continue
        s = dict(s, path=os.path.join(suite, s["scene"]),
                 probe_path=os.path.join(suite, s["probe"]) if s.get("probe") else None)
        scenes.append(s)
    scenes.append({"name": "cornell", "path": os.path.join(build, "scenes", "cornell.glb"), "probe_path": None})
    if a.scenes or mode.get("scenes"):
        wanted = a.scenes.split(",") if a.scenes else mode["scenes"]
        scenes = [s for s in scenes if s["name"] in wanted]
    worker = Worker(binary, mode["size"], a.threads, scratch, a.tile)
    started = time.monotonic()
    log("== adaptive rendering (%s): %d scenes, %dx%d px, cap %d spp, %d threads, load average %s" % (
        mode_name, len(scenes), mode["size"], mode["size"], mode["cap"], a.threads,
        open("/proc/loadavg").read().split()[0]))
    if skipped:
        log("  left out: " + ", ".join(skipped))
    rows, results = [], {}
    for scene in scenes:
        t0 = time.monotonic()
        ref, ref_var, meta = reference(worker, scene, mode, refs_dir)
        scene["ref_spp"], scene["ref_noise"] = meta["spp"], meta["noise_relmse"]
        res = {"ref": meta, "ceiling": allocation_ceiling(ref, ref_var)}
        if parts & {"1", "2", "3"}:
            res["uniform"], res["adaptive"] = ladders(worker, scene, ref, ref_var, mode, rows)
        if "2" in parts:
            res["honesty"] = honesty(worker, scene, ref, ref_var, mode, res["uniform"], rows)
        if "3" in parts and scene["name"] in BIAS_SCENES:
            ad = [r for r in res["adaptive"] if r["stop_reason"] == "target_error"] or res["adaptive"]
            pick = min(ad, key=lambda r: abs(math.log(max(r["mean_spp"], 1.0) / 48.0)))
            res["bias"] = bias(worker, scene, ref, ref_var, pick["target"], mode, rows)
        results[scene["name"]] = res
        log("  %-13s reference %5d spp (noise %.1e%s), %5.1f s" % (
            scene["name"], meta["spp"], meta["noise_relmse"], ", cached" if meta.get("cached") else "",
            time.monotonic() - t0))
        try:
            if "uniform" in res:
                chart(os.path.join(charts, "%s_error_vs_time.png" % scene["name"]), scene["name"], res["uniform"],
                      res["adaptive"], meta["noise_relmse"])
        except ImportError as e:
            log("  no chart (%s)" % e)

    md = ["# Target-error rendering benchmarks (%s mode)" % mode_name, "",
          "%dx%d px (%d tiles of %dx%d, decisions per 8x8 block), mis, Sobol, %d render threads, cap %d spp; "
          "references: independent sampler, mis, their own noise subtracted from every relMSE. Machine: %d cores, "
          "load average %s at the end." % (
              mode["size"], mode["size"], (-(-mode["size"] // (a.tile or 32))) ** 2, a.tile or 32, a.tile or 32,
              a.threads, mode["cap"], os.cpu_count(), open("/proc/loadavg").read().split()[0]), ""]
    # Part 1 table
    md += ["## 1. Error against time: time to true relMSE %g, uniform vs adaptive" % THRESHOLD, "",
           "render: the CLI's render wall time (loading excluded); CPU: the whole process's user + system "
           "seconds (steadier than wall time on a loaded machine). `~`: extrapolated along "
           "slope -1 past the ladder. CV: coefficient of variation of the per-tile true relMSE, uniform 64 spp "
           "(uneven: CV >= %.1f). Equal-error speedup: t_uniform(E_a) / t_adaptive at each adaptive render "
           "(uniform time interpolated at the adaptive render's true error), taken at 1e-3 (log-log between the "
           "adaptive renders around it): it does not depend on how sparse the target ladder is." % UNEVEN_CV, "",
           "| scene | ref spp (noise) | tile CV | uneven | uniform t(1e-3) render / CPU | adaptive t(1e-3) "
           "render / CPU | uniform/adaptive render | CPU | equal-error speedup render / CPU | adaptive ladder: target -> "
           "true relMSE (mean spp) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for name, res in results.items():
        if "uniform" not in res:
            continue
        u64 = next((r for r in res["uniform"] if "cv" in r), None)
        cv = u64["cv"] if u64 else float("nan")
        tu, mu = time_to(res["uniform"], "render_s")
        ta, ma = time_to(res["adaptive"], "render_s")
        tuw, muw = time_to(res["uniform"], "cpu_s")
        taw, maw = time_to(res["adaptive"], "cpu_s")
        first = min(res["uniform"], key=lambda r: r["spp"])
        below = first["relmse"] <= THRESHOLD
        ratio = tu / ta if tu and ta and not below else float("nan")
        ratio_w = tuw / taw if tuw and taw and not below else float("nan")
        res["ratio"], res["ratio_wall"], res["cv"] = ratio, ratio_w, cv
        eq_cpu, _ = equal_error_speedup(res["uniform"], res["adaptive"], "cpu_s")
        eq_render, _ = equal_error_speedup(res["uniform"], res["adaptive"], "render_s")
        res["eq_cpu"], res["eq_render"] = eq_cpu, eq_render
        eq_cell = "n/a" if below or eq_cpu is None else "%.2fx / %.2fx" % (eq_render, eq_cpu)
        lad = ", ".join("%g -> %.1e (%.0f)" % (r["target"], r["relmse"], r["mean_spp"]) for r in res["adaptive"])
        md.append("| %s | %d (%.1e) | %.2f | %s | %s / %s | %s / %s | %s | %s | %s | %s |" % (
            name, res["ref"]["spp"], res["ref"]["noise_relmse"], cv, "yes" if cv >= UNEVEN_CV else "no",
            fmt_t(tu, mu), fmt_t(tuw, muw), fmt_t(ta, ma), fmt_t(taw, maw),
            ("n/a (below %g at %d spp)" % (THRESHOLD, first["spp"])) if below else
            "%.2fx%s" % (ratio, "" if (mu and ma) else " (extrapolated)"),
            "n/a" if below else "%.2fx" % ratio_w, eq_cell, lad))
    md += ["", "### 1b. Time until every tile is at true relMSE <= 1e-3 (the worst 32x32 tile's), CPU seconds", "",
           "What a rule stopping every tile at the target would equalise (the allowance aims at the mean "
           "instead, 1c): reaching E in the WORST tile costs N max(v_i)/E uniform and sum(v_i)/E with every tile "
           "at E: max/mean of the per-tile error (uniform, 64 spp) is that rule's ideal speedup.", "",
           "Samples: the spp (adaptive: mean spp) to reach 1e-3, uniform / adaptive = ratio (no timing noise, but "
           "blind to the tiles' different costs per sample; cap-bound: the adaptive ladder reached the cap before "
           "1e-3, so both extrapolate from the same render).", "",
           "| scene | tile max/mean (ideal) | uniform t (worst tile) | adaptive t | uniform/adaptive | samples to mean "
           "1e-3 | samples to worst-tile 1e-3 |", "|---|---|---|---|---|---|---|"]
    for name, res in results.items():
        if "uniform" not in res:
            continue
        u64 = next((r for r in res["uniform"] if "max_over_mean" in r), None)
        tu, mu = time_to(res["uniform"], "cpu_s", "worst_tile")
        ta, ma = time_to(res["adaptive"], "cpu_s", "worst_tile")
        first = min(res["uniform"], key=lambda r: r["spp"])
        if first["worst_tile"] <= THRESHOLD:
            cell = "n/a (below at %d spp)" % first["spp"]
        else:
            cell = "%.2fx%s" % (tu / ta, "" if (mu and ma) else " (extrapolated)") if tu and ta else "n/a"
        res["worst_ratio"] = tu / ta if tu and ta else float("nan")
        # Samples (mean spp) instead of seconds: free of timing noise, blind to per-tile sample costs.
        spp_cells = []
        for metric in ("relmse", "worst_tile"):
            su, msu = time_to(res["uniform"], "mean_spp", metric)
            sa, msa = time_to(res["adaptive"], "mean_spp", metric)
            best = min(res["adaptive"], key=lambda r: r[metric])
            capped = best[metric] > THRESHOLD and best["mean_spp"] >= mode["cap"]
            spp_cells.append("%s%.0f / %s%.0f = %s%s" % ("" if msu else "~", su, "" if msa else "~", sa,
                                                        "%.2fx" % (su / sa), " (cap-bound)" if capped else ""))
        md.append("| %s | %.2f | %s | %s | %s | %s | %s |" % (name, u64["max_over_mean"] if u64 else float("nan"),
                                                             fmt_t(tu, mu), fmt_t(ta, ma), cell, *spp_cells))
        su, _ = time_to(res["uniform"], "mean_spp", "relmse")
        sa, _ = time_to(res["adaptive"], "mean_spp", "relmse")
        res["samples_ratio"] = su / sa if su and sa else float("nan")
    uneven = [(n, r) for n, r in results.items() if "ratio" in r and r["cv"] >= UNEVEN_CV and
              not math.isnan(r["ratio"])]
    md += ["", "Uneven scenes, target >= 1.5x (time to 1e-3, render / CPU; equal-error CPU): %s" % (
        ", ".join("%s %.2fx / %.2fx; %s%s" % (n, r["ratio"], r["ratio_wall"],
                                             "%.2fx" % r["eq_cpu"] if r["eq_cpu"] else "n/a",
                                             "" if max(r["ratio"], r["ratio_wall"]) >= 1.5 else " (MISSED)")
                  for n, r in uneven) or "none uneven"), ""]
    md += ["### 1c. The ceiling: the most any allocation could save", "",
           "With each pixel's relative variance per sample v known exactly (the reference's variance layer) and "
           "equal cost per sample, a mean relMSE E takes mean(v)/E samples a pixel uniform and mean(sqrt v_u)^2/E "
           "with samples in proportion to sqrt(v_u) in each unit u (v_u: the mean of its pixels). Their ratio is "
           "the most a rule deciding per unit can save in samples, knowing v (a rule that estimates v does "
           "worse), before the units' different costs per sample (time). Per pixel, per 8x8 block (the decision "
           "unit), per 32x32 tile; against the samples ratio achieved (1b, mean 1e-3) and the time ratio (1).", "",
           "| scene | per pixel | 8x8 blocks | 32x32 tiles | achieved: samples | achieved: CPU time |",
           "|---|---|---|---|---|---|"]
    for name, res in results.items():
        if "uniform" not in res:
            continue
        c = res["ceiling"]
        md.append("| %s | %.2fx | %.2fx | %.2fx | %.2fx | %.2fx |" % (
            name, c[1], c[8], c[32], res.get("samples_ratio", float("nan")), res.get("ratio_wall", float("nan"))))
    md.append("")
    # Part 2 table
    if "2" in parts:
        md += ["## 2. Honesty of the estimate: estimated / true relMSE (uniform, Sobol, %d seeds)" % mode["seeds"], "",
               "Ratio of the seed-averaged estimate to the seed-averaged true relMSE [per-seed range]; target "
               "0.67-1.5. ref/true@256: the reference's own noise against the true error at 256 spp.", "",
               "| scene | " + " | ".join("%d spp" % s for s in HONESTY_SPP) + " | independent sampler, 256 spp "
               "| ref/true@256 | verdict (Sobol) |",
               "|---|" + "---|" * len(HONESTY_SPP) + "---|---|---|"]
        for name, res in results.items():
            h = res.get("honesty")
            if not h:
                continue
            ok = all(0.67 <= h[s]["ratio"] <= 1.5 for s in HONESTY_SPP)
            bad = [s for s in HONESTY_SPP if not 0.67 <= h[s]["ratio"] <= 1.5]
            t256 = h[256]["true"]
            md.append("| %s | %s | %.2f [%.2f-%.2f] | %.2f | %s |" % (
                name, " | ".join("%.2f [%.2f-%.2f]" % (h[s]["ratio"], h[s]["lo"], h[s]["hi"]) for s in HONESTY_SPP),
                h["independent"]["ratio"], h["independent"]["lo"], h["independent"]["hi"],
                res["ref"]["noise_relmse"] / t256 if t256 > 0 else float("nan"),
                "pass" if ok else "FAIL at %s spp" % ",".join(map(str, bad))))
        md.append("")
    if "3" in parts:
        md += ["## 3. No bias from stopping: z of the seed-averaged adaptive image's mean against the reference's",
               "", "Control: uniform renders with the same seeds at the power of 2 nearest the mean spp, the "
               "same statistic (no stopping: what heavy tails alone do to it).", "",
               "| scene | target | seeds | mean spp | z R / G / B | worst | rel. diff (worst ch.) | worst tile t "
               "(%d dof) | control: uniform spp, worst z |" % (mode["bias_seeds"] - 1),
               "|---|---|---|---|---|---|---|---|---|"]
        for name, res in results.items():
            b = res.get("bias")
            if not b:
                continue
            md.append("| %s | %g | %d | %.1f | %s | %+.2f (%s)%s | %+.2e | %+.2f | %d, %+.2f |" % (
                name, b["target"], b["seeds"], b["mean_spp"], " / ".join("%+.2f" % z for z in b["z"]),
                b["worst_z"], b["worst_channel"], "" if abs(b["worst_z"]) < 3 else " **BIAS?**", b["rel_diff"],
                b["tile_worst_t"], b["control_spp"], b["control_z"]))
        md.append("")
    status = 0
    if "4" in parts and not a.skip_mitsuba:
        scenes4 = [{"name": "cornell", "gltf": os.path.join(build, "scenes", "cornell.gltf")}, diffuse_sun_sky(build, out)]
        for sc4 in scenes4:
            log("== 4. against Mitsuba 3 at its best sampler (%s)" % sc4["name"])
            try:
                mr = mitsuba_part(a, mode, worker, rows, build, out, sc4)
            except Exception as e:  # reported, and a failure
                log("adaptive_bench: Mitsuba part FAILED on %s: %s" % (sc4["name"], e))
                md += ["## 4. Against Mitsuba 3: %s" % sc4["name"], "", "FAILED: %s" % e, ""]
                status = 1
                continue
            md += mitsuba_table(mr, mode)
    write_csv(os.path.join(out, "adaptive.csv"), rows)
    md.append("Total time of this run: %.0f s." % (time.monotonic() - started))
    text = "\n".join(md) + "\n"
    with open(os.path.join(out, "adaptive_summary.md"), "w") as f:
        f.write(text)
    log()
    log(text)
    log("results: %s, %s, charts in %s" % (os.path.join(out, "adaptive_summary.md"), os.path.join(out, "adaptive.csv"),
                                           charts))
    return status


if __name__ == "__main__":
    sys.exit(main())
