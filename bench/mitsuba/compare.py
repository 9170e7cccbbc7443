#!/usr/bin/env python3
"""Tessera vs Mitsuba 3 on the Cornell box: time and error at equal spp.

Both renderers get the same scene (cornell.gltf, exported to Mitsuba by
gltf_to_mitsuba.py), size and spp. Each is timed as a whole process (start,
scene load, render, EXR write) and by its own account of the render (Tessera's
"rendered ... in X s", Mitsuba's mi.render time including its JIT compile;
Mitsuba's warm, already-compiled render time is reported too). Each image is
compared with its OWN renderer's converged reference (many more spp, other
seeds; cached under OUT/refs):

  relMSE        = mean over pixels and channels of (x - ref)^2 / (ref^2 + 1e-2)
  ref noise     = mean of Var[ref] / (ref^2 + 1e-2), Var[ref] estimated from the
                  spread of the reference's independent passes; it is what the
                  reference's own noise adds to relMSE, and is subtracted
  time x relMSE = cost of a given error (lower is better; halving the error
                  costs twice the time for any unbiased renderer)

and the two converged references are compared with each other: image mean and
per-channel means in percent, and their per-pixel relMSE (less both noises).

Tessera runs with --sampler sobol (its default) and --sampler independent;
Mitsuba with its 'independent' sampler.

usage: compare.py --build BUILD --out OUT [--quick] [--width W] [--height H] [--spp N]
                  [--ref-spp N] [--ref-pass-spp N] [--repeat N] [--variant auto|llvm_ad_rgb|scalar_rgb]
                  [--mis-heuristic balance|power] [--no-cache]
"""
import argparse
import csv
import glob
import hashlib
import json
import os
import re
import resource
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import gltf_to_mitsuba  # noqa: E402

EPS = 1e-2
REF_SEED = 1000


def log(msg):
    print(msg, flush=True)


def load_average():
    try:
        with open("/proc/loadavg") as f:
            return " ".join(f.read().split()[:3])
    except OSError:
        return "n/a"


def read_exr(path):
    import mitsuba as mi
    return np.array(mi.Bitmap(path), dtype=np.float64)[:, :, :3]


def write_exr(path, img):
    import mitsuba as mi
    mi.Bitmap(np.ascontiguousarray(img, dtype=np.float32)).write(path)


def relmse(x, ref):
    return float(np.mean((x - ref) ** 2 / (ref ** 2 + EPS)))


def ref_noise(var, ref):
    return float(np.mean(var / (ref ** 2 + EPS)))


def run_timed(cmd, env=None):
    """subprocess.run with its wall time and CPU time (user + system, all its threads)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return p, wall, cpu


def find_libllvm():
    """The libLLVM that the karellen-llvm-core wheel installed into this venv, if any."""
    for pattern in ("lib/libLLVM.so*", "lib/libLLVM-*.so*", "lib/**/libLLVM*.so*"):
        hits = sorted(glob.glob(os.path.join(sys.prefix, pattern), recursive=True))
        if hits:
            return hits[0]
    return None


# -- running the renderers ----------------------------------------------------
class Tessera:
    LINE = re.compile(r"rendered \d+x\d+ at \d+ spp \(\w+\) in ([0-9.]+) s \(load ([0-9.]+) s\): "
                      r"([0-9.]+) Mpaths/s, ([0-9.]+) Mrays/s")

    def __init__(self, binary, scene, width, height, heuristic):
        self.binary, self.scene, self.width, self.height, self.heuristic = binary, scene, width, height, heuristic

    def render(self, out, spp, seed, sampler):
        cmd = [self.binary, "render", self.scene, "--width", str(self.width), "--height", str(self.height),
               "--spp", str(spp), "--seed", str(seed), "--sampler", sampler, "--mis-heuristic", self.heuristic,
               "-o", out]
        p, wall, cpu = run_timed(cmd)
        if p.returncode != 0:
            raise RuntimeError("tessera-worker failed (%d): %s\n%s" % (p.returncode, " ".join(cmd), p.stderr[-2000:]))
        m = self.LINE.search(p.stderr)
        if not m:
            raise RuntimeError("cannot parse tessera-worker's report: %s" % p.stderr[-500:])
        return {"process_s": wall, "cpu_s": cpu, "render_s": float(m.group(1)), "load_s": float(m.group(2)),
                "mpaths_s": float(m.group(3)), "mrays_s": float(m.group(4))}


class Mitsuba:
    def __init__(self, xml, width, height, variant, env):
        self.xml, self.width, self.height, self.variant, self.env = xml, width, height, variant, env

    def render(self, out, spp, seed, passes=1, variance=None, warm=False):
        cmd = [sys.executable, os.path.join(HERE, "mitsuba_render.py"), self.xml, "-o", out, "--variant",
               self.variant, "--spp", str(spp), "--seed", str(seed), "--width", str(self.width), "--height",
               str(self.height), "--passes", str(passes)]
        if variance:
            cmd += ["--variance", variance]
        if warm:
            cmd += ["--warm"]
        p, wall, cpu = run_timed(cmd, self.env)
        if p.returncode != 0:
            raise RuntimeError("mitsuba_render.py failed (%d) with variant %s:\n%s" % (
                p.returncode, self.variant, (p.stderr + p.stdout)[-3000:]))
        info = json.loads(p.stdout.strip().splitlines()[-1])
        info["process_s"] = wall
        info["cpu_s"] = cpu
        return info


def pick_variant(requested, xml, env, scratch):
    """llvm_ad_rgb if a tiny render works with it, else scalar_rgb (with the reason)."""
    candidates = ["llvm_ad_rgb", "scalar_rgb"] if requested == "auto" else [requested]
    reasons = []
    for v in candidates:
        try:
            Mitsuba(xml, 16, 16, v, env).render(os.path.join(scratch, "probe_%s.exr" % v), 1, 0)
            return v, reasons
        except (RuntimeError, ValueError) as e:
            lines = [l.strip() for l in str(e).splitlines() if l.strip()]
            errors = [l for l in lines if re.search(r"error|exception|cannot|could not", l, re.I)]
            reasons.append("%s failed: %s" % (v, " | ".join(errors[:2] or lines[-3:])[:600]))
            log("note: " + reasons[-1])
    raise RuntimeError("no Mitsuba variant works: " + "; ".join(reasons))


# -- references ---------------------------------------------------------------
def file_digest(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        h.update(f.read())
    return h.hexdigest()[:12]


def tessera_reference(t, refs, key, ref_spp, pass_spp, use_cache):
    mean_path, var_path = os.path.join(refs, key + ".exr"), os.path.join(refs, key + "_var.npy")
    meta_path = os.path.join(refs, key + ".json")
    if use_cache and all(os.path.exists(p) for p in (mean_path, var_path, meta_path)):
        log("  cached: %s" % mean_path)
        return read_exr(mean_path), np.load(var_path), json.load(open(meta_path))
    passes = max(2, ref_spp // pass_spp)
    mean = m2 = None
    tmp = os.path.join(refs, key + "_pass.exr")
    t0 = time.perf_counter()
    for k in range(passes):
        t.render(tmp, pass_spp, REF_SEED + k, "sobol")
        img = read_exr(tmp)
        if mean is None:
            mean, m2 = np.zeros_like(img), np.zeros_like(img)
        delta = img - mean
        mean += delta / (k + 1)
        m2 += delta * (img - mean)
        log("  tessera reference pass %d/%d (%.0f s)" % (k + 1, passes, time.perf_counter() - t0))
    os.remove(tmp)
    var = m2 / (passes - 1) / passes
    meta = {"spp": passes * pass_spp, "passes": passes, "sampler": "sobol", "seconds": time.perf_counter() - t0}
    write_exr(mean_path, mean)
    np.save(var_path, var)
    json.dump(meta, open(meta_path, "w"))
    return read_exr(mean_path), var, meta


def mitsuba_reference(m, refs, key, ref_spp, pass_spp, use_cache):
    mean_path, var_path = os.path.join(refs, key + ".exr"), os.path.join(refs, key + "_var.npy")
    meta_path = os.path.join(refs, key + ".json")
    if use_cache and all(os.path.exists(p) for p in (mean_path, var_path, meta_path)):
        log("  cached: %s" % mean_path)
        return read_exr(mean_path), np.load(var_path), json.load(open(meta_path))
    passes = max(2, ref_spp // pass_spp)
    info = m.render(mean_path, pass_spp, REF_SEED, passes=passes, variance=var_path)
    meta = {"spp": passes * pass_spp, "passes": passes, "sampler": "independent", "seconds": info["process_s"],
            "variant": m.variant}
    json.dump(meta, open(meta_path, "w"))
    return read_exr(mean_path), np.load(var_path), meta


# -- main ---------------------------------------------------------------------
def main():
    ap = argparse.ArgumentParser(description="Tessera vs Mitsuba 3 on the Cornell box")
    ap.add_argument("--build", required=True, help="Tessera's build folder (bin/tessera-worker, scenes/)")
    ap.add_argument("--out", required=True, help="where results and cached references go")
    ap.add_argument("--quick", action="store_true", help="64x64 @ 64 spp, references 1024 spp, 3 repeats")
    ap.add_argument("--width", type=int)
    ap.add_argument("--height", type=int)
    ap.add_argument("--spp", type=int)
    ap.add_argument("--ref-spp", type=int)
    ap.add_argument("--ref-pass-spp", type=int)
    ap.add_argument("--repeat", type=int)
    ap.add_argument("--variant", default="auto")
    ap.add_argument("--mis-heuristic", default="balance", choices=["balance", "power"],
                    help="Tessera's MIS heuristic (Mitsuba's 'path' uses the power heuristic)")
    ap.add_argument("--no-cache", action="store_true", help="re-render the references")
    a = ap.parse_args()
    q = a.quick
    width = a.width or (64 if q else 256)
    height = a.height or (64 if q else 256)
    spp = a.spp or (64 if q else 256)
    ref_spp = a.ref_spp or (1024 if q else 4096)
    pass_spp = a.ref_pass_spp or (128 if q else 256)
    repeat = a.repeat or (3 if q else 1)

    os.makedirs(a.out, exist_ok=True)
    scratch = os.path.join(a.out, "mitsuba_work")
    refs = os.path.join(a.out, "refs")
    os.makedirs(scratch, exist_ok=True)
    os.makedirs(refs, exist_ok=True)
    import mitsuba as mi
    mi.set_variant("scalar_rgb")  # this process only reads and writes EXRs

    binary = os.path.join(a.build, "bin", "tessera-worker")
    gltf = os.path.join(a.build, "scenes", "cornell.gltf")
    for p in (binary, gltf):
        if not os.path.exists(p):
            raise SystemExit("compare.py: missing %s (build Tessera first)" % p)

    env = dict(os.environ)
    llvm = env.get("DRJIT_LIBLLVM_PATH") or find_libllvm()
    if llvm:
        env["DRJIT_LIBLLVM_PATH"] = llvm
    log("Mitsuba %s, libLLVM %s, load average %s" % (mi.__version__, llvm or "(none found)", load_average()))

    xml_dir = os.path.join(scratch, "cornell")
    gltf_to_mitsuba.export(gltf, xml_dir, width, height, spp)
    xml = os.path.join(xml_dir, "scene.xml")
    variant, variant_notes = pick_variant(a.variant, xml, env, scratch)
    log("Mitsuba variant: %s" % variant)

    t = Tessera(binary, gltf, width, height, a.mis_heuristic)
    m = Mitsuba(xml, width, height, variant, env)

    digest = file_digest(gltf)
    log("references (%d spp in passes of %d, seeds from %d; cached under %s):" % (ref_spp, pass_spp, REF_SEED, refs))
    t_key = "tessera_%s_%dx%d_%d_%d_%s" % (digest, width, height, ref_spp, pass_spp, a.mis_heuristic)
    m_key = "mitsuba_%s_%dx%d_%d_%d_%s" % (digest, width, height, ref_spp, pass_spp, variant)
    t_ref, t_var, t_meta = tessera_reference(t, refs, t_key, ref_spp, pass_spp, not a.no_cache)
    m_ref, m_var, m_meta = mitsuba_reference(m, refs, m_key, ref_spp, pass_spp, not a.no_cache)

    load_before = load_average()
    log("equal-spp runs: %dx%d @ %d spp, seed 0, %d repeat(s) (medians), load average %s" % (
        width, height, spp, repeat, load_before))
    runs = []
    for sampler in ("sobol", "independent"):
        out = os.path.join(a.out, "tessera_%s_%dspp.exr" % (sampler, spp))
        times = [t.render(out, spp, 0, sampler) for _ in range(repeat)]
        img = read_exr(out)
        runs.append({"renderer": "tessera", "config": "sampler=%s mis=%s" % (sampler, a.mis_heuristic),
                     "process_s": float(np.median([x["process_s"] for x in times])),
                     "cpu_s": float(np.median([x["cpu_s"] for x in times])),
                     "render_s": float(np.median([x["render_s"] for x in times])), "warm_s": None,
                     "image": img, "ref": t_ref, "var": t_var, "ref_meta": t_meta, "file": out})
        log("  tessera %-11s process %.3f s (CPU %.3f s), render %.3f s" % (
            sampler, runs[-1]["process_s"], runs[-1]["cpu_s"], runs[-1]["render_s"]))
    out = os.path.join(a.out, "mitsuba_%dspp.exr" % spp)
    infos = [m.render(out, spp, 0) for _ in range(repeat)]
    # The steady state, kernels compiled: a render after the timed one, in a process of its own.
    warm = m.render(os.path.join(scratch, "warm.exr"), spp, 0, warm=True)
    runs.append({"renderer": "mitsuba", "config": "%s independent" % variant,
                 "process_s": float(np.median([x["process_s"] for x in infos])),
                 "cpu_s": float(np.median([x["cpu_s"] for x in infos])),
                 "render_s": float(np.median([x["render_s"] for x in infos])),
                 "warm_s": warm["warm_s"],
                 "image": read_exr(out), "ref": m_ref, "var": m_var, "ref_meta": m_meta, "file": out})
    log("  mitsuba %-11s process %.3f s (CPU %.3f s), render %.3f s (warm %.3f s)" % (
        "independent", runs[-1]["process_s"], runs[-1]["cpu_s"], runs[-1]["render_s"], runs[-1]["warm_s"]))
    load_after = load_average()
    mitsuba_run = runs[-1]

    for r in runs:
        r["relmse_raw"] = relmse(r["image"], r["ref"])
        r["ref_noise"] = ref_noise(r["var"], r["ref"])
        r["relmse"] = max(r["relmse_raw"] - r["ref_noise"], 0.0)
        r["cost_process"] = r["process_s"] * r["relmse"]
        r["cost_render"] = r["render_s"] * r["relmse"]
        r["cost_cpu"] = r["cpu_s"] * r["relmse"]
        r["wall_ratio"] = r["process_s"] / mitsuba_run["process_s"]
        r["cpu_ratio"] = r["cpu_s"] / mitsuba_run["cpu_s"]
        r["render_ratio"] = r["render_s"] / mitsuba_run["render_s"]

    # Converged means: Tessera's reference against Mitsuba's.
    t_mean, m_mean = t_ref.reshape(-1, 3).mean(0), m_ref.reshape(-1, 3).mean(0)
    agree = 100.0 * (t_mean.mean() - m_mean.mean()) / m_mean.mean()
    agree_ch = 100.0 * (t_mean - m_mean) / m_mean
    # Standard error of the image means, from the references' variance estimates.
    se = 100.0 * np.sqrt(t_var.reshape(-1, 3).sum(0) / t_var.reshape(-1, 3).shape[0] ** 2 +
                         m_var.reshape(-1, 3).sum(0) / m_var.reshape(-1, 3).shape[0] ** 2) / m_mean
    cross_raw = relmse(t_ref, m_ref)
    cross = cross_raw - ref_noise(t_var, m_ref) - ref_noise(m_var, m_ref)

    # -- report -----------------------------------------------------------
    log("")
    log("Cornell box %dx%d @ %d spp; references %d spp (Tessera, sobol) and %d spp (Mitsuba); "
        "load average %s -> %s" % (width, height, spp, t_meta["spp"], m_meta["spp"], load_before, load_after))
    hdr = "%-8s %-30s %7s %7s %8s %7s %6s %6s %9s %8s %9s %9s" % (
        "renderer", "configuration", "wall_s", "cpu_s", "render_s", "warm_s", "/M wall", "/M cpu", "relMSE",
        "ref noise", "wall*rMSE", "cpu*rMSE")
    log(hdr)
    log("-" * len(hdr))
    for r in runs:
        log("%-8s %-30s %7.2f %7.2f %8.2f %7s %6.2f %6.2f %9.3e %8.1e %9.3e %9.3e" % (
            r["renderer"], r["config"], r["process_s"], r["cpu_s"], r["render_s"],
            "%.2f" % r["warm_s"] if r["warm_s"] is not None else "-", r["wall_ratio"], r["cpu_ratio"], r["relmse"],
            r["ref_noise"], r["cost_process"], r["cost_cpu"]))
    log("(wall_s, cpu_s: the whole process; render_s: its own account of the render; warm_s: Mitsuba's render "
        "once its kernels are compiled; /M: ratio to Mitsuba)")
    log("")
    log("converged means, Tessera vs Mitsuba: image %+.3f%%; R %+.3f%%, G %+.3f%%, B %+.3f%% "
        "(standard error %.3f/%.3f/%.3f%%)" % (agree, agree_ch[0], agree_ch[1], agree_ch[2], se[0], se[1], se[2]))
    log("  Tessera ref mean RGB %s, Mitsuba ref mean RGB %s" % (
        ", ".join("%.5f" % v for v in t_mean), ", ".join("%.5f" % v for v in m_mean)))
    log("  per-pixel relMSE between the references: %.2e (raw %.2e, less both references' noise%s)" % (
        cross, cross_raw, "; <= 0: no difference beyond noise" if cross <= 0 else ""))
    for note in variant_notes:
        log("  note: " + note)

    csv_path = os.path.join(a.out, "mitsuba_compare.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["renderer", "config", "width", "height", "spp", "repeats", "process_s", "cpu_s", "render_s",
                    "warm_s", "wall_ratio_vs_mitsuba", "cpu_ratio_vs_mitsuba", "render_ratio_vs_mitsuba", "relmse",
                    "relmse_raw", "ref_noise", "time_x_relmse_process", "time_x_relmse_cpu", "time_x_relmse_render", "ref_spp", "ref_mean_r", "ref_mean_g",
                    "ref_mean_b", "means_agreement_pct", "agreement_r_pct", "agreement_g_pct", "agreement_b_pct",
                    "refs_cross_relmse", "mitsuba_version", "loadavg_before", "loadavg_after"])
        for r in runs:
            mean = r["ref"].reshape(-1, 3).mean(0)
            w.writerow([r["renderer"], r["config"], width, height, spp, repeat, "%.4f" % r["process_s"],
                        "%.4f" % r["cpu_s"], "%.4f" % r["render_s"], "" if r["warm_s"] is None else "%.4f" % r["warm_s"],
                        "%.4f" % r["wall_ratio"], "%.4f" % r["cpu_ratio"], "%.4f" % r["render_ratio"],
                        "%.6e" % r["relmse"], "%.6e" % r["relmse_raw"], "%.3e" % r["ref_noise"],
                        "%.6e" % r["cost_process"], "%.6e" % r["cost_cpu"], "%.6e" % r["cost_render"], r["ref_meta"]["spp"], "%.6f" % mean[0], "%.6f" % mean[1],
                        "%.6f" % mean[2], "%.4f" % agree, "%.4f" % agree_ch[0], "%.4f" % agree_ch[1],
                        "%.4f" % agree_ch[2], "%.4e" % cross, mi.__version__, load_before.split()[0],
                        load_after.split()[0]])
    log("wrote %s" % csv_path)
    try:
        figure(os.path.join(a.out, "mitsuba_compare.png"), runs, t_ref, m_ref)
        log("wrote %s" % os.path.join(a.out, "mitsuba_compare.png"))
    except Exception as e:  # the figure is a convenience, never a failure
        log("note: no figure (%s)" % e)
    return 0


def figure(path, runs, t_ref, m_ref):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def tonemap(x):
        x = np.clip(x, 0, None)
        return np.clip(np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055), 0, 1)

    panels = [("Tessera reference", tonemap(t_ref)), ("Mitsuba reference", tonemap(m_ref))]
    diff = (t_ref - m_ref).mean(2) / (m_ref.mean(2) + 0.1)
    for r in runs:
        panels.append(("%s %s\nrelMSE %.2e" % (r["renderer"], r["config"].split()[0], r["relmse"]),
                       tonemap(r["image"])))
    fig, axes = plt.subplots(1, len(panels) + 1, figsize=(3 * (len(panels) + 1), 3.4))
    for ax, (title, img) in zip(axes, panels):
        ax.imshow(img)
        ax.set_title(title, fontsize=8)
        ax.axis("off")
    im = axes[-1].imshow(diff, cmap="coolwarm", vmin=-0.05, vmax=0.05)
    axes[-1].set_title("(T - M) / (M + 0.1), refs", fontsize=8)
    axes[-1].axis("off")
    fig.colorbar(im, ax=axes[-1], fraction=0.046)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RuntimeError as e:
        print("compare.py: %s" % e, file=sys.stderr)
        sys.exit(1)
