#!/usr/bin/env python3
"""Before/after: the images of two tessera-worker builds, compared.

For a change to the render maths: every suite scene (SCENES/suite/manifest.json,
its scene file and optional probe, as bench/accuracy/run_suite.py reads it)
x strategy (mis, bsdf, light) x sampler (sobol, independent) is rendered by
both binaries with the same arguments and the same seed (1):

  tessera-worker render SCENE [--probe P] --width W --height H --spp N
      --strategy S --sampler X --seed 1 --threads T --variance --quiet -o OUT.exr

usage: compare_builds.py --before OLD/tessera-worker --after NEW/tessera-worker
                         --scenes BUILD/scenes --out DIR [--size 64] [--spp 64]
                         [--refs DIR] [--ref-spp N] [--quick] [--threads T] [--z 4]
                         [--only-scenes a,b] [--strategies mis,bsdf,light]
                         [--samplers sobol,independent] [--no-calibrate] [--strict]
       compare_builds.py --self-test --before BIN --scenes BUILD/scenes --out DIR [--quick]

Per (scene, strategy, sampler), printed and in OUT/compare_builds.csv:
  identical      the two EXRs' pixel data bit for bit, every channel (RGB, the
                 variance channels, the sample counts), NaNs included
  mean           image mean (all pixels and channels) of each, and
                 rel_mean_diff = (mean_after - mean_before) / mean_before
                 ("n/a" where the before image is black)
  relMSE         each against a converged reference, the same definition as
                 bench/accuracy/run_suite.py and bench/mitsuba/compare.py:
                 mean over pixels and channels of (x - ref)^2 / (ref^2 + 1e-2)
                 (raw: the reference's own noise, ref_noise, is not subtracted;
                 it is the same for both builds), and ratio = after / before
  verdict        see below

The reference: one per scene, rendered by the BEFORE binary, mis, independent
sampler, seed 7340033 (no compared render uses it), --ref-spp samples (default
64 x --spp), cached in --refs (default OUT/refs) under a key of the scene and
probe contents, size, spp and the before binary's sha256, so a rerun against
the same baseline renders no reference.

The verdict, "unchanged within noise", is two z-tests at |z| < Z (--z, default
4: with 72 rows x 4 statistics, a false alarm about 1 run in 50 if the tests'
assumptions held):
  z_mean    paired test of the difference of the image means, worst channel:
            d_p = after_p - before_p per pixel, z = mean(d) / (std(d) / sqrt(pixels)).
  z_relmse  paired test of the relMSE difference over pixels: with
            e_p = the pixel's relative squared error (mean over channels),
            d_p = e_p(after) - e_p(before), z = mean(d) / (std(d) / sqrt(pixels)).
Pairing per pixel is what makes them sensitive: the same seed makes the two
builds' samples, and so their noise, alike pixel by pixel, and the noise
cancels in d; where a change decorrelates them (other random numbers drawn),
the test degrades gracefully to that of two independent renders. Both assume
pixels independent of each other (each pixel's own random sequence; the
calibration below checks it) and take the spread of d across pixels as its
noise: a bias that varies over the image inflates that spread, so the tests
are conservative there. The CSV also has z_mean_unpaired, the same mean
difference over sqrt(SE_after^2 + SE_before^2) with SE^2 = sum of the
variance channels (variance of each pixel's mean) / pixels^2: it ignores the
shared seed and is far less sensitive (a -4% bias, sun_sky at --max-depth 2,
read z = -2.1 at 32x32 @ 16 spp where the paired test read -16.6). A
significant mean shift is still "unchanged within noise" when it is below
NEGLIGIBLE_Z (1%) of one render's own standard error (|z_mean_unpaired| <
0.01) and relMSE moved by less than NEGLIGIBLE_RELMSE (0.1%): a change of
float maths moves every path by rounding, which the paired test can resolve
(a shift of 1e-8 of the mean read z = -35 on the furnace) though no render
could show it. Otherwise a CHANGED verdict is statistical: the ratio and
rel_mean_diff columns say how big the change is (a change of 0.4% in relMSE
can be significant when it is in every pixel).
Rows: "identical" (bit-identical, nothing to test), "unchanged within noise",
"CHANGED: mean" / "CHANGED: relMSE worse" / "CHANGED: relMSE better" (which
test failed), "black as expected" (delta-lights-only scenes under --strategy
bsdf, and the manifest's expect_black scenes: both images must be exactly 0,
anything else is "CHANGED: not black"; no ratio or relative difference is
formed from a zero).

Calibration (on unless --no-calibrate): the before binary renders each row
once more with seed 2, and the same two tests run between its seed-1 and
seed-2 images. Those are independent renders of the same build, so |z| should
stay below Z; where it does not, the z-tests are unreliable for that row
(heavy-tailed estimators, a variance channel that underestimates at low spp)
and the verdict says "(calibration failed: ...)". The seed-to-seed relMSE
ratio (seed2/seed1, column calib_relmse_ratio) shows how far relMSE moves by
chance alone, a scale for reading the after/before ratio; it is wider than
that ratio's own noise, which the shared seed narrows.

Self-test (--self-test): the before binary is used as the after binary too,
and the exit status is 1 unless every row is bit-identical (the renders are
deterministic for a given seed and thread count: the harness must say so).

Exit status: 0; 1 with --strict if a row is CHANGED, with --self-test if a row
is not identical; 2 on a usage error or a failed render.

Needs numpy (bench/accuracy/exr.py reads the EXRs with it): Debian's
python3-numpy (docker/debian-packages.txt) or bench/.venv; run under another
python3 without numpy, the script re-executes itself with /usr/bin/python3.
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
ACCURACY = os.path.join(HERE, "accuracy")
VENV_PY = os.path.join(HERE, ".venv", "bin", "python")
sys.path.insert(0, ACCURACY)
# bench/accuracy's helpers (standard library at import; exr.py, numpy, is imported when an image is read)
from run_suite import reference_noise, sha256_file  # noqa: E402

STRATEGIES = ["mis", "bsdf", "light"]
SAMPLERS = ["sobol", "independent"]
EPS = 1e-2  # relMSE's denominator term, as run_suite.py and mitsuba/compare.py
REF_SEED = 7340033
SEED = 1
CALIB_SEED = 2
MODES = {"quick": {"size": 32, "spp": 16}, "full": {"size": 64, "spp": 64}}
REF_SPP_FACTOR = 64
SUMMARY_RE = re.compile(r"rendered (\d+)x(\d+) at (\d+) spp \(([\w-]+)\) in ([\d.]+) s")


def ensure_numpy():
    try:
        import numpy  # noqa: F401
        return
    except ImportError:
        pass
    if os.environ.get("TESSERA_COMPARE_REEXEC") == "1":
        sys.exit("compare_builds: needs numpy (python3-numpy, or bench/.venv)")
    os.environ["TESSERA_COMPARE_REEXEC"] = "1"
    for py in (VENV_PY, "/usr/bin/python3"):
        if os.path.exists(py) and os.path.realpath(py) != os.path.realpath(sys.executable):
            os.execv(py, [py, os.path.abspath(__file__)] + sys.argv[1:])
    sys.exit("compare_builds: needs numpy (python3-numpy, or bench/.venv)")


def load_manifest(scenes_dir, only):
    path = os.path.join(scenes_dir, "suite", "manifest.json")
    if not os.path.exists(path):
        raise SystemExit("compare_builds: missing %s (build the scenes target)" % path)
    suite = os.path.dirname(path)  # scene and probe paths are relative to the manifest
    out = []
    for s in json.load(open(path))["scenes"]:
        if only and s["name"] not in only:
            continue
        s = dict(s)
        s["path"] = os.path.join(suite, s["scene"])
        s["probe_path"] = os.path.join(suite, s["probe"]) if s.get("probe") else None
        out.append(s)
    if only and len(out) != len(only):
        raise SystemExit("compare_builds: unknown scene(s): %s" % ", ".join(set(only) - {s["name"] for s in out}))
    return out


class Worker:
    def __init__(self, path, size, threads):
        self.path, self.size, self.threads = path, size, threads

    def render(self, scene, strategy, sampler, spp, seed, out):
        cmd = [self.path, "render", scene["path"]]
        if scene.get("probe_path"):
            cmd += ["--probe", scene["probe_path"]]
        cmd += ["--width", str(self.size), "--height", str(self.size), "--spp", str(spp),
                "--strategy", strategy, "--sampler", sampler, "--seed", str(seed),
                "--variance", "-o", out]
        if self.threads:
            cmd += ["--threads", str(self.threads)]
        # Not --quiet: its summary line carries the render time.
        t0 = time.monotonic()
        try:
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        except OSError as e:  # e.g. the binary being relinked under us
            raise RuntimeError("%s: %s" % (" ".join(cmd), e))
        wall = time.monotonic() - t0
        if p.returncode != 0:
            raise RuntimeError("%s failed (%d): %s" % (" ".join(cmd), p.returncode, p.stderr.strip()[-500:]))
        m = SUMMARY_RE.search(p.stderr)
        return {"wall_s": wall, "render_s": float(m.group(5)) if m else float("nan")}


def load(path):
    import numpy as np
    from exr import read_exr
    planes, attrs = read_exr(path)
    if "variance.R" not in planes:
        raise RuntimeError("%s has no variance channels (tessera-worker --variance)" % path)
    rgb = np.stack([planes[c] for c in "RGB"], axis=-1).astype(np.float64)
    var = np.stack([planes["variance." + c] for c in "RGB"], axis=-1).astype(np.float64)
    return {"planes": planes, "rgb": rgb, "var": var,
            "nonfinite": int(attrs.get("tessera:nonfinite_samples", "0"))}


def bit_identical(a, b):
    import numpy as np
    if sorted(a["planes"]) != sorted(b["planes"]):
        return False
    for k, pa in a["planes"].items():
        pb = b["planes"][k]
        if pa.shape != pb.shape or not np.array_equal(pa.view(np.uint32), pb.view(np.uint32)):
            return False
    return True


def pixel_error(img, ref):
    """Per pixel, the relative squared error averaged over channels; its mean is relMSE."""
    d = img - ref
    return (d * d / (ref * ref + EPS)).mean(axis=-1)


def z_of(diff, se):
    if se > 0:
        return diff / se
    return 0.0 if diff == 0 else math.copysign(math.inf, diff)


def z_mean(a, b):
    """Paired over pixels, worst channel: d_p = a_p - b_p, z = mean(d) / (std(d) / sqrt(pixels))."""
    import numpy as np
    n = a["rgb"].shape[0] * a["rgb"].shape[1]
    worst = 0.0
    for c in range(3):
        d = (a["rgb"][..., c] - b["rgb"][..., c]).ravel()
        sd = float(np.std(d, ddof=1)) if n > 1 else 0.0
        z = z_of(float(d.mean()), sd / math.sqrt(n))
        if abs(z) > abs(worst):
            worst = z
    return worst


def z_mean_unpaired(a, b):
    """Worst channel: (mean_a - mean_b) / sqrt(SE_a^2 + SE_b^2), SE from the variance channels."""
    n = a["rgb"].shape[0] * a["rgb"].shape[1]
    worst = 0.0
    for c in range(3):
        se = math.sqrt(float(a["var"][..., c].sum() + b["var"][..., c].sum())) / n
        z = z_of(float(a["rgb"][..., c].mean() - b["rgb"][..., c].mean()), se)
        if abs(z) > abs(worst):
            worst = z
    return worst


def z_relmse(ea, eb):
    """Paired z of relMSE(a) - relMSE(b) over pixels."""
    import numpy as np
    d = (ea - eb).ravel()
    n = d.size
    sd = float(np.std(d, ddof=1)) if n > 1 else 0.0
    return z_of(float(d.mean()), sd / math.sqrt(n))


def ratio(a, b):
    if b == 0:
        return 1.0 if a == 0 else math.inf
    return a / b


def make_reference(worker, scene, ref_spp, refs_dir, worker_hash):
    key_src = json.dumps({"scene": sha256_file(scene["path"]),
                          "probe": sha256_file(scene["probe_path"]) if scene.get("probe_path") else None,
                          "size": worker.size, "spp": ref_spp, "seed": REF_SEED, "worker": worker_hash,
                          "version": 1}, sort_keys=True)
    key = hashlib.sha256(key_src.encode()).hexdigest()[:16]
    base = os.path.join(refs_dir, "%s_%dpx_%dspp_%s" % (scene["name"], worker.size, ref_spp, key))
    cached = os.path.exists(base + ".exr") and os.path.exists(base + ".json")
    if not cached:
        tmp = base + ".tmp.exr"
        stats = worker.render(scene, "mis", "independent", ref_spp, REF_SEED, tmp)
        os.replace(tmp, base + ".exr")
        with open(base + ".json", "w") as f:
            json.dump({"scene": scene["name"], "spp": ref_spp, "render_s": stats["render_s"], "key": key_src}, f,
                      indent=1)
    ref = load(base + ".exr")
    ref["noise"] = reference_noise(ref["rgb"], ref["var"])
    ref["cached"] = cached
    return ref


# A shift the paired test resolves but that is below this fraction of one
# render's standard error, with relMSE within this ratio of 1, is rounding.
NEGLIGIBLE_Z = 0.01
NEGLIGIBLE_RELMSE = 1e-3


def compare(scene, strategy, before, after, calib, ref, z_max):
    """One row: before/after (and optionally before seed 2) against each other and the reference."""
    black_expected = bool(scene.get("expect_black")) or (bool(scene.get("delta_lights_only")) and strategy == "bsdf")
    eb, ea = pixel_error(before["rgb"], ref["rgb"]), pixel_error(after["rgb"], ref["rgb"])
    mb, ma = float(before["rgb"].mean()), float(after["rgb"].mean())
    row = {"identical": bit_identical(before, after), "mean_before": mb, "mean_after": ma,
           "rel_mean_diff": (ma - mb) / mb if mb != 0 else (0.0 if ma == 0 else None),
           "relmse_before": float(eb.mean()), "relmse_after": float(ea.mean()), "ref_noise": ref["noise"],
           "max_before": float(before["rgb"].max()), "max_after": float(after["rgb"].max()),
           "nonfinite_before": before["nonfinite"], "nonfinite_after": after["nonfinite"],
           "black_expected": black_expected}
    row["relmse_ratio"] = ratio(row["relmse_after"], row["relmse_before"])
    row["z_mean"] = z_mean(after, before)
    row["z_mean_unpaired"] = z_mean_unpaired(after, before)
    row["z_relmse"] = z_relmse(ea, eb)
    calib_bad = []
    if calib is not None:
        ec = pixel_error(calib["rgb"], ref["rgb"])
        row["calib_z_mean"] = z_mean(calib, before)
        row["calib_z_relmse"] = z_relmse(ec, eb)
        row["calib_relmse_ratio"] = ratio(float(ec.mean()), row["relmse_before"])
        if not black_expected:
            calib_bad = [n for n in ("z_mean", "z_relmse") if abs(row["calib_" + n]) >= z_max]
    if black_expected:
        both_black = row["max_before"] == 0 and row["max_after"] == 0 and \
            float(before["rgb"].min()) == 0 and float(after["rgb"].min()) == 0
        row["verdict"] = "black as expected" if both_black else "CHANGED: not black"
        if row["identical"] and both_black:
            row["verdict"] = "identical (black as expected)"
        return row
    if row["identical"]:
        row["verdict"] = "identical"
        return row
    if not (math.isfinite(ma) and math.isfinite(mb)):
        row["verdict"] = "CHANGED: non-finite pixels"
    elif abs(row["z_mean"]) >= z_max and abs(row["z_mean_unpaired"]) < NEGLIGIBLE_Z and \
            abs(row["relmse_ratio"] - 1.0) < NEGLIGIBLE_RELMSE:
        # Real (the paired test sees it) but far below either render's own
        # noise: the rounding of changed float maths, not a changed estimator.
        row["verdict"] = "unchanged within noise (a shift of %.1e of one render's noise)" % abs(row["z_mean_unpaired"])
    elif abs(row["z_mean"]) >= z_max:
        row["verdict"] = "CHANGED: mean"
    elif abs(row["z_relmse"]) >= z_max:
        row["verdict"] = "CHANGED: relMSE %s" % ("worse" if row["z_relmse"] > 0 else "better")
    else:
        row["verdict"] = "unchanged within noise"
    if calib_bad:
        row["verdict"] += " (calibration failed: seed-to-seed %s)" % ", ".join(calib_bad)
    return row


CSV_FIELDS = ["scene", "strategy", "sampler", "size", "spp", "identical", "verdict", "mean_before", "mean_after",
              "rel_mean_diff", "z_mean", "z_mean_unpaired", "relmse_before", "relmse_after", "relmse_ratio", "z_relmse",
              "ref_noise",
              "ref_spp", "calib_z_mean", "calib_z_relmse", "calib_relmse_ratio", "max_before", "max_after",
              "nonfinite_before", "nonfinite_after", "render_s_before", "render_s_after"]


def fmt(v, spec="%.4g"):
    if v is None or v == "":
        return "n/a"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return spec % v


def print_row(r, out):
    line = ("%-14s %-5s %-11s %-3s mean %s -> %s (%s)  z %s  relMSE %s -> %s (x%s, z %s)%s  %s" % (
        r["scene"], r["strategy"], r["sampler"], "==" if r["identical"] else "!=",
        fmt(r["mean_before"], "%.4g"), fmt(r["mean_after"], "%.4g"),
        "n/a" if r["rel_mean_diff"] is None else "%+.2e" % r["rel_mean_diff"], fmt(r["z_mean"], "%+.1f"),
        fmt(r["relmse_before"], "%.3e"), fmt(r["relmse_after"], "%.3e"), fmt(r["relmse_ratio"], "%.4f"),
        fmt(r["z_relmse"], "%+.1f"),
        "  seed2/seed1 x%s" % fmt(r["calib_relmse_ratio"], "%.3f") if r.get("calib_relmse_ratio") not in (None, "")
        else "", r["verdict"]))
    print(line, flush=True)
    out.write(line + "\n")


def run(args):
    mode = dict(MODES["quick" if args.quick else "full"])
    size = args.size or mode["size"]
    spp = args.spp or mode["spp"]
    ref_spp = args.ref_spp or REF_SPP_FACTOR * spp
    before_path = os.path.abspath(args.before)
    after_path = os.path.abspath(before_path if args.self_test else args.after)
    for f in (before_path, after_path):
        if not os.access(f, os.X_OK):
            print("compare_builds: %s is not an executable" % f, file=sys.stderr)
            return 2
    only = args.only_scenes.split(",") if args.only_scenes else None
    scenes = load_manifest(os.path.abspath(args.scenes), only)
    strategies = args.strategies.split(",")
    samplers = args.samplers.split(",")
    for s in strategies:
        if s not in STRATEGIES:
            print("compare_builds: unknown strategy %s" % s, file=sys.stderr)
            return 2
    for s in samplers:
        if s not in SAMPLERS:
            print("compare_builds: unknown sampler %s" % s, file=sys.stderr)
            return 2
    out_dir = os.path.abspath(args.out)
    refs_dir = os.path.abspath(args.refs) if args.refs else os.path.join(out_dir, "refs")
    renders = os.path.join(out_dir, "compare_renders")
    for d in (out_dir, refs_dir, renders):
        os.makedirs(d, exist_ok=True)
    before, after = Worker(before_path, size, args.threads), Worker(after_path, size, args.threads)
    before_hash, after_hash = sha256_file(before_path), sha256_file(after_path)
    calibrate = not args.no_calibrate
    txt = open(os.path.join(out_dir, "compare_builds.txt"), "w")

    def say(s):
        print(s, flush=True)
        txt.write(s + "\n")

    say("== compare_builds%s: %d scenes x %d strategies x %d samplers, %dx%d px, %d spp, seed %d, threads %s, "
        "reference %d spp (before, mis), |z| < %g%s" % (
            " (self-test)" if args.self_test else "", len(scenes), len(strategies), len(samplers), size, size, spp,
            SEED, args.threads or "all", ref_spp, args.z, ", calibration seed %d" % CALIB_SEED if calibrate else ""))
    say("   before %s (sha256 %s)" % (before_path, before_hash[:12]))
    say("   after  %s (sha256 %s)%s" % (after_path, after_hash[:12],
                                        "  [same file contents]" if before_hash == after_hash else ""))
    started = time.monotonic()
    rows = []
    try:
        for scene in scenes:
            t0 = time.monotonic()
            ref = make_reference(before, scene, ref_spp, refs_dir, before_hash)
            say("-- %s: reference %d spp%s, noise %.1e, %.1f s%s" % (
                scene["name"], ref_spp, " (cached)" if ref["cached"] else "", ref["noise"], time.monotonic() - t0,
                "; delta lights only: bsdf is black by design" if scene.get("delta_lights_only") else
                "; expected black" if scene.get("expect_black") else ""))
            for strategy in strategies:
                for sampler in samplers:
                    stem = os.path.join(renders, "%s_%s_%s" % (scene["name"], strategy, sampler))
                    sb = before.render(scene, strategy, sampler, spp, SEED, stem + "_before.exr")
                    sa = after.render(scene, strategy, sampler, spp, SEED, stem + "_after.exr")
                    ib, ia = load(stem + "_before.exr"), load(stem + "_after.exr")
                    ic = None
                    if calibrate:
                        before.render(scene, strategy, sampler, spp, CALIB_SEED, stem + "_before_seed2.exr")
                        ic = load(stem + "_before_seed2.exr")
                    r = compare(scene, strategy, ib, ia, ic, ref, args.z)
                    r.update({"scene": scene["name"], "strategy": strategy, "sampler": sampler, "size": size,
                              "spp": spp, "ref_spp": ref_spp, "render_s_before": sb["render_s"],
                              "render_s_after": sa["render_s"]})
                    rows.append(r)
                    print_row(r, txt)
    except RuntimeError as e:
        say("compare_builds: %s" % e)
        return 2
    finally:
        if not args.keep_renders:
            shutil.rmtree(renders, ignore_errors=True)
    csv_path = os.path.join(out_dir, "compare_builds.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("%.6g" % v if isinstance(v, float) else
                            int(v) if isinstance(v, bool) else "" if v is None else v)
                        for k, v in r.items() if k in CSV_FIELDS})
    n = len(rows)
    n_id = sum(r["identical"] for r in rows)
    counts = {}
    for r in rows:
        key = r["verdict"].split(" (")[0]
        counts[key] = counts.get(key, 0) + 1
    calib_failed = sum("calibration failed" in r["verdict"] for r in rows)
    changed = [r for r in rows if r["verdict"].startswith("CHANGED")]
    ratios = [r["relmse_ratio"] for r in rows if not r["black_expected"] and math.isfinite(r["relmse_ratio"])
              and r["relmse_ratio"] > 0]
    gmean = math.exp(sum(math.log(x) for x in ratios) / len(ratios)) if ratios else float("nan")
    say("")
    for r in changed:
        say("  %s/%s/%s: %s (z_mean %s, z_relmse %s, relMSE x%s)" % (
            r["scene"], r["strategy"], r["sampler"], r["verdict"], fmt(r["z_mean"], "%+.1f"),
            fmt(r["z_relmse"], "%+.1f"), fmt(r["relmse_ratio"], "%.4f")))
    say("summary: %d rows, %d bit-identical; %s; relMSE after/before geometric mean x%.4f over %d rows; "
        "%d rows with a failed calibration; %.0f s -> %s" % (
            n, n_id, ", ".join("%d %s" % (c, k) for k, c in sorted(counts.items())), gmean, len(ratios),
            calib_failed, time.monotonic() - started, csv_path))
    txt.close()
    if args.self_test:
        if n_id != n:
            print("compare_builds: SELF-TEST FAILED: %d of %d rows differ with the same binary" % (n - n_id, n))
            return 1
        print("compare_builds: self-test passed: all %d rows bit-identical" % n)
    if args.strict and changed:
        return 1
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", required=True, help="the old tessera-worker (also renders the references)")
    ap.add_argument("--after", help="the new tessera-worker")
    ap.add_argument("--scenes", required=True, help="BUILD/scenes (its suite/manifest.json lists the scenes)")
    ap.add_argument("--out", required=True, help="compare_builds.{csv,txt} go here")
    ap.add_argument("--refs", help="reference cache (default OUT/refs)")
    ap.add_argument("--size", type=int, help="image width = height (default 64, quick 32)")
    ap.add_argument("--spp", type=int, help="samples per pixel (default 64, quick 16)")
    ap.add_argument("--ref-spp", type=int, help="reference spp (default 64 x spp)")
    ap.add_argument("--quick", action="store_true", default=os.environ.get("BENCH_QUICK", "0") not in ("", "0"),
                    help="32x32 @ 16 spp (default with BENCH_QUICK=1)")
    ap.add_argument("--threads", type=int, default=0, help="render threads per render (0: all cores)")
    ap.add_argument("--z", type=float, default=4.0, help="|z| threshold of the verdict (default 4)")
    ap.add_argument("--only-scenes", help="comma-separated subset of the manifest's scenes")
    ap.add_argument("--strategies", default=",".join(STRATEGIES))
    ap.add_argument("--samplers", default=",".join(SAMPLERS))
    ap.add_argument("--no-calibrate", action="store_true", help="skip the before binary's seed-2 renders")
    ap.add_argument("--self-test", action="store_true", help="--after = --before; exit 1 unless all bit-identical")
    ap.add_argument("--strict", action="store_true", help="exit 1 if any row is CHANGED")
    ap.add_argument("--keep-renders", action="store_true", help="keep the EXRs in OUT/compare_renders")
    args = ap.parse_args()
    if not args.self_test and not args.after:
        ap.error("--after is required (or --self-test)")
    ensure_numpy()
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
