#!/usr/bin/env python3
"""Tessera vs Mitsuba 3: time and error at equal spp and at equal time.

The scenes: the Cornell box and every scene of the suite that exports to
Mitsuba unchanged (diffuse BSDFs, area lights, a uniform probe: furnace,
many_lights, indirect_gap), each exported by gltf_to_mitsuba.py from the same
glTF Tessera renders. Mitsuba runs in every variant asked for (llvm_ad_rgb and
scalar_rgb by default). Per scene:

  equal spp     Tessera (sobol and independent samplers) and each Mitsuba
                variant with each of its samplers (independent, stratified,
                multijitter, orthogonal, ldsampler; each reports the spp it
                rounds to) at the same size and spp; per variant the sampler
                with the least process time x relMSE is "Mitsuba best", which
                the ratios and the equal-time run use; timed as whole processes
                (start, load, render, EXR write; Mitsuba's JIT compile
                included) and by their own account of the render; Mitsuba's
                warm, already-compiled render time is reported too;
  equal time    each Mitsuba variant's best sampler at the spp that fits Tessera's process
                time (from a line through Mitsuba's timings at spp and spp/4:
                start-up plus a cost per sample), rendered and measured;
  accuracy      each image against its OWN renderer's converged reference
                (many more spp, other seeds; cached under OUT/refs):
                  relMSE    = mean over pixels and channels of (x - ref)^2 / (ref^2 + 1e-2)
                  ref noise = mean of Var[ref] / (ref^2 + 1e-2), Var[ref] from the
                              spread of the reference's independent passes
                              (subtracted from relMSE)
                and the two converged references against each other: image and
                per-channel means, which must agree within 1% (exit status 1
                otherwise: an accuracy test of Tessera), and per-pixel relMSE.

usage: compare.py --build BUILD --out OUT [--quick] [--width W] [--height H] [--spp N]
                  [--suite-size S] [--suite-spp N] [--scenes a,b] [--ref-spp N] [--ref-pass-spp N]
                  [--repeat N] [--variants llvm_ad_rgb,scalar_rgb] [--samplers a,b] [--mis-heuristic balance|power]
                  [--no-cache]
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
# Converged means must agree to this, per channel (the accuracy bar).
AGREEMENT_PCT = 1.0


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

    def __init__(self, binary, scene, width, height, heuristic, probe=None):
        self.binary, self.scene, self.width, self.height, self.heuristic = binary, scene, width, height, heuristic
        self.probe = probe

    def render(self, out, spp, seed, sampler):
        cmd = [self.binary, "render", self.scene, "--width", str(self.width), "--height", str(self.height),
               "--spp", str(spp), "--seed", str(seed), "--sampler", sampler, "--mis-heuristic", self.heuristic,
               "-o", out] + (["--probe", self.probe] if self.probe else [])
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

    def render(self, out, spp, seed, passes=1, variance=None, warm=False, sampler="independent"):
        cmd = [sys.executable, os.path.join(HERE, "mitsuba_render.py"), self.xml, "-o", out, "--variant",
               self.variant, "--spp", str(spp), "--seed", str(seed), "--width", str(self.width), "--height",
               str(self.height), "--passes", str(passes), "--sampler", sampler]
        if variance:
            cmd += ["--variance", variance]
        if warm:
            cmd += ["--warm"]
        p, wall, cpu = run_timed(cmd, self.env)
        if p.returncode != 0:
            raise RuntimeError("mitsuba_render.py failed (%d) with variant %s:\n%s" % (
                p.returncode, self.variant, (p.stderr + p.stdout)[-3000:]))
        try:
            # Mitsuba's coloured warnings share stdout: the report is the last
            # line, after any escape codes left on it.
            last = p.stdout.strip().splitlines()[-1]
            info = json.loads(last[last.index("{"):])
        except (ValueError, IndexError):
            raise RuntimeError("mitsuba_render.py printed no report with variant %s, sampler %s:\n%s" % (
                self.variant, sampler, (p.stderr + p.stdout)[-3000:]))
        info["process_s"] = wall
        info["cpu_s"] = cpu
        return info


def check_variant(variant, xml, env, scratch):
    """Raises RuntimeError, with the reason in a line, if a tiny render fails with `variant`."""
    try:
        Mitsuba(xml, 16, 16, variant, env).render(os.path.join(scratch, "probe_%s.exr" % variant), 1, 0)
    except (RuntimeError, ValueError) as e:
        lines = [l.strip() for l in str(e).splitlines() if l.strip()]
        errors = [l for l in lines if re.search(r"error|exception|cannot|could not", l, re.I)]
        raise RuntimeError("%s failed: %s" % (variant, " | ".join(errors[:2] or lines[-3:])[:600]))


# -- references ---------------------------------------------------------------
def file_digest(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        h.update(f.read())
    return h.hexdigest()[:12]


def reference_files(refs, key, use_cache):
    """(mean.exr, variance.npy, meta.json) paths of a reference, and its
    (mean, variance, meta) when cached."""
    paths = os.path.join(refs, key + ".exr"), os.path.join(refs, key + "_var.npy"), os.path.join(refs, key + ".json")
    if use_cache and all(os.path.exists(p) for p in paths):
        log("  cached: %s" % paths[0])
        return paths, (read_exr(paths[0]), np.load(paths[1]), json.load(open(paths[2])))
    return paths, None


def tessera_reference(t, refs, key, ref_spp, pass_spp, use_cache):
    (mean_path, var_path, meta_path), cached = reference_files(refs, key, use_cache)
    if cached:
        return cached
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
    (mean_path, var_path, meta_path), cached = reference_files(refs, key, use_cache)
    if cached:
        return cached
    passes = max(2, ref_spp // pass_spp)
    info = m.render(mean_path, pass_spp, REF_SEED, passes=passes, variance=var_path)
    meta = {"spp": passes * pass_spp, "passes": passes, "sampler": "independent", "seconds": info["process_s"],
            "variant": m.variant}
    json.dump(meta, open(meta_path, "w"))
    return read_exr(mean_path), np.load(var_path), meta


# -- one scene ----------------------------------------------------------------
class Scene:
    """A scene of the comparison: its glTF, optional probe, size and spp."""

    def __init__(self, name, gltf, probe, width, height, spp):
        self.name, self.gltf, self.probe, self.width, self.height, self.spp = name, gltf, probe, width, height, spp


def timed_runs(render, repeat):
    """Medians of `repeat` runs of render() (each returns a timing dict)."""
    infos = [render() for _ in range(repeat)]
    return {k: float(np.median([x[k] for x in infos])) for k in ("process_s", "cpu_s", "render_s")}


def equal_time_spp(t_full, t_quarter, spp, budget, spp_quarter=None):
    """Mitsuba's spp that takes `budget` seconds of process time, from a line
    through its two timings (spp and spp_quarter, by default spp/4; the spp
    the sampler really rendered, which some round): start-up plus a cost per
    sample. Where the two timings differ by less than their noise (tiny
    renders that are all start-up), the line says nothing: the whole time is
    taken as the cost of the samples, which errs towards fewer spp, and never
    more than 16x spp."""
    quarter = spp_quarter or max(1, spp // 4)
    if t_full - t_quarter > 0.05 * t_full and spp > quarter:
        per_spp = (t_full - t_quarter) / (spp - quarter)
        startup = t_full - per_spp * spp
    else:
        per_spp, startup = t_full / spp, 0.0
    n = int(round((budget - startup) / per_spp))
    return min(max(1, n), 16 * spp), startup, per_spp


def compare_scene(sc, a, variants, env, scratch, refs, repeat, ref_spp, pass_spp):
    """Equal-spp and equal-time runs of Tessera and every Mitsuba variant on one
    scene; returns its result rows and the agreement of the converged means."""
    binary = os.path.join(a.build, "bin", "tessera-worker")
    xml_dir = os.path.join(scratch, sc.name)
    gltf_to_mitsuba.export(sc.gltf, xml_dir, sc.width, sc.height, sc.spp, probe=sc.probe)
    xml = os.path.join(xml_dir, "scene.xml")
    t = Tessera(binary, sc.gltf, sc.width, sc.height, a.mis_heuristic, sc.probe)
    digest = file_digest(sc.gltf) + (file_digest(sc.probe) if sc.probe else "")
    log("")
    log("== %s: %dx%d @ %d spp" % (sc.name, sc.width, sc.height, sc.spp))
    log("references (%d spp in passes of %d, seeds from %d; cached under %s):" % (ref_spp, pass_spp, REF_SEED, refs))
    size = "%s_%s_%dx%d_%d_%d" % (sc.name, digest, sc.width, sc.height, ref_spp, pass_spp)
    t_ref, t_var, t_meta = tessera_reference(t, refs, "tessera_%s_%s" % (size, a.mis_heuristic), ref_spp, pass_spp,
                                             not a.no_cache)
    # One Mitsuba reference, from the first variant: every variant estimates the same integral.
    ref_variant = variants[0]
    m_ref_renderer = Mitsuba(xml, sc.width, sc.height, ref_variant, env)
    m_ref, m_var, m_meta = mitsuba_reference(m_ref_renderer, refs, "mitsuba_%s_%s" % (size, ref_variant), ref_spp,
                                             pass_spp, not a.no_cache)

    load_before = load_average()
    runs = []
    for sampler in ("sobol", "independent"):
        out = os.path.join(a.out, "tessera_%s_%s_%dspp.exr" % (sc.name, sampler, sc.spp))
        timing = timed_runs(lambda: t.render(out, sc.spp, 0, sampler), repeat)
        runs.append(dict(timing, renderer="tessera", config="sampler=%s mis=%s" % (sampler, a.mis_heuristic),
                         spp=sc.spp, kind="equal spp", warm_s=None, image=read_exr(out), ref=t_ref, var=t_var,
                         ref_meta=t_meta))
        log("  tessera %-28s %4d spp  process %6.3f s (CPU %6.3f s), render %6.3f s" % (
            runs[-1]["config"], sc.spp, runs[-1]["process_s"], runs[-1]["cpu_s"], runs[-1]["render_s"]))
    tessera_default = runs[0]
    for v in variants:
        m = Mitsuba(xml, sc.width, sc.height, v, env)
        # Every sampler at equal spp: the peer at its best, not at the
        # sampler nobody who cares about noise picks.
        per_sampler = []
        for sampler in a.samplers:
            out = os.path.join(a.out, "mitsuba_%s_%s_%s_%dspp.exr" % (sc.name, v, sampler, sc.spp))
            timing = timed_runs(lambda: m.render(out, sc.spp, 0, sampler=sampler), repeat)
            warm = m.render(os.path.join(scratch, "warm.exr"), sc.spp, 0, warm=True, sampler=sampler)
            row = dict(timing, renderer="mitsuba", config="%s %s" % (v, sampler), spp=warm["actual_spp"],
                       kind="equal spp", warm_s=warm["warm_s"], image=read_exr(out), ref=m_ref, var=m_var,
                       ref_meta=m_meta, variant=v, sampler=sampler)
            row["relmse"] = max(relmse(row["image"], m_ref) - ref_noise(m_var, m_ref), 0.0)
            per_sampler.append(row)
            runs.append(row)
            log("  mitsuba %-28s %4d spp  process %6.3f s (CPU %6.3f s), render %6.3f s (warm %.3f s), relMSE %.3e" % (
                row["config"], row["spp"], row["process_s"], row["cpu_s"], row["render_s"], row["warm_s"],
                row["relmse"]))
        best = min(per_sampler, key=lambda r: r["process_s"] * r["relmse"])
        best["best"] = True
        log("  mitsuba %s best: %s (process time x relMSE %.3e)" % (v, best["sampler"], best["process_s"] * best["relmse"]))
        # Equal time, best sampler: as many spp as fit in Tessera's process time at sc.spp.
        quarter_info = {}

        def quarter_render():
            quarter_info.update(m.render(os.path.join(scratch, "quarter.exr"), max(1, sc.spp // 4), 0,
                                         sampler=best["sampler"]))
            return quarter_info
        t_quarter = timed_runs(quarter_render, repeat)["process_s"]
        n_eq, startup, per_spp = equal_time_spp(best["process_s"], t_quarter, best["spp"], tessera_default["process_s"],
                                                quarter_info["actual_spp"])
        out_eq = os.path.join(a.out, "mitsuba_%s_%s_equal_time.exr" % (sc.name, v))
        info = {}

        def equal_time_render():
            info.update(m.render(out_eq, n_eq, 0, sampler=best["sampler"]))
            return info
        timing = timed_runs(equal_time_render, repeat)
        runs.append(dict(timing, renderer="mitsuba", config="%s %s" % (v, best["sampler"]), spp=info["actual_spp"],
                         kind="equal time", warm_s=None, image=read_exr(out_eq), ref=m_ref, var=m_var,
                         ref_meta=m_meta, variant=v, sampler=best["sampler"],
                         note="start-up %.2f s + %.4f s/spp" % (startup, per_spp)))
        log("  mitsuba %-28s %4d spp  process %6.3f s (Tessera's %.3f s; start-up %.2f s + %.4f s/spp)" % (
            runs[-1]["config"], runs[-1]["spp"], runs[-1]["process_s"], tessera_default["process_s"], startup, per_spp))
    load_after = load_average()

    for r in runs:
        r["relmse_raw"] = relmse(r["image"], r["ref"])
        r["ref_noise"] = ref_noise(r["var"], r["ref"])
        r["relmse"] = max(r["relmse_raw"] - r["ref_noise"], 0.0)
        r["cost_process"] = r["process_s"] * r["relmse"]
        r["cost_render"] = r["render_s"] * r["relmse"]
        r["cost_cpu"] = r["cpu_s"] * r["relmse"]
        r["nonfinite"] = int(np.count_nonzero(~np.isfinite(r["image"])))
    for r in runs:  # ratios against the same variant's best sampler at equal spp (Tessera: the first variant's)
        m = next((x for x in runs if x["renderer"] == "mitsuba" and x.get("best") and
                  (r["renderer"] == "tessera" or x["variant"] == r["variant"])), None)
        r["wall_ratio"] = r["process_s"] / m["process_s"]
        r["cpu_ratio"] = r["cpu_s"] / m["cpu_s"]
        r["render_ratio"] = r["render_s"] / m["render_s"]
        r["vs"] = m["config"]

    # Converged means: Tessera's reference against Mitsuba's, with the standard
    # error of that difference from both references' variance estimates.
    t_mean, m_mean = t_ref.reshape(-1, 3).mean(0), m_ref.reshape(-1, 3).mean(0)
    n = t_var.reshape(-1, 3).shape[0]
    se_ch = np.sqrt(t_var.reshape(-1, 3).sum(0) / n ** 2 + m_var.reshape(-1, 3).sum(0) / n ** 2)
    agreement = {
        "image_pct": 100.0 * (t_mean.mean() - m_mean.mean()) / m_mean.mean(),
        "channel_pct": 100.0 * (t_mean - m_mean) / m_mean,
        "se_pct": 100.0 * se_ch / m_mean,
        "cross": relmse(t_ref, m_ref) - ref_noise(t_var, m_ref) - ref_noise(m_var, m_ref),
        "t_mean": t_mean, "m_mean": m_mean,
    }
    agreement["ok"] = bool(np.all(np.abs(agreement["channel_pct"]) <= AGREEMENT_PCT))

    hdr = "%-8s %-30s %-10s %5s %7s %7s %8s %7s %7s %7s %9s %8s %9s" % (
        "renderer", "configuration", "run", "spp", "wall_s", "cpu_s", "render_s", "warm_s", "wall/M", "cpu/M",
        "relMSE", "ref noise", "wall*rMSE")
    log("")
    log("%s %dx%d; references %d spp (Tessera, sobol) and %d spp (Mitsuba %s); load average %s -> %s" % (
        sc.name, sc.width, sc.height, t_meta["spp"], m_meta["spp"], ref_variant, load_before, load_after))
    log(hdr)
    log("-" * len(hdr))
    for r in runs:
        log("%-8s %-30s %-10s %5d %7.2f %7.2f %8.2f %7s %7.2f %7.2f %9.3e %8.1e %9.3e" % (
            r["renderer"], r["config"], r["kind"], r["spp"], r["process_s"], r["cpu_s"], r["render_s"],
            "%.2f" % r["warm_s"] if r["warm_s"] is not None else "-", r["wall_ratio"], r["cpu_ratio"], r["relmse"],
            r["ref_noise"], r["cost_process"]))
    log("(wall/M, cpu/M: ratio to the Mitsuba variant's best sampler at equal spp (Tessera: %s's); equal time: the "
        "best sampler's spp that fit Tessera's wall time at %d spp)" % (variants[0], sc.spp))
    for v in variants:
        eq = next(r for r in runs if r["kind"] == "equal time" and r["variant"] == v)
        log("  equal time, %s: relMSE Tessera %.3e vs Mitsuba %.3e (%d spp in %.2f s): Mitsuba/Tessera %.2f" % (
            v, tessera_default["relmse"], eq["relmse"], eq["spp"], eq["process_s"],
            eq["relmse"] / max(tessera_default["relmse"], 1e-300)))
    ag = agreement
    log("  converged means, Tessera vs Mitsuba: image %+.3f%%; R %+.3f%%, G %+.3f%%, B %+.3f%% (standard error "
        "%.3f/%.3f/%.3f%%): %s" % (ag["image_pct"], *ag["channel_pct"], *ag["se_pct"],
                                   "AGREE (within %g%%)" % AGREEMENT_PCT if ag["ok"] else
                                   "DISAGREE (beyond %g%%)" % AGREEMENT_PCT))
    log("  per-pixel relMSE between the references: %.2e (less both references' noise%s)" % (
        ag["cross"], "; <= 0: no difference beyond noise" if ag["cross"] <= 0 else ""))
    try:
        figure(os.path.join(a.out, "mitsuba_compare_%s.png" % sc.name), runs, t_ref, m_ref)
    except Exception as e:  # the figure is a convenience, never a failure
        log("note: no figure (%s)" % e)
    return runs, agreement, (load_before, load_after), t_meta


def lambertian_suite(build, width, height, spp, scratch):
    """The suite's scenes that export to Mitsuba unchanged (diffuse materials,
    area lights, a uniform probe), and why each other one does not."""
    manifest_path = os.path.join(build, "scenes", "suite", "manifest.json")
    if not os.path.exists(manifest_path):
        raise RuntimeError("missing %s (build Tessera first)" % manifest_path)
    scenes, skipped = [], []
    for entry in json.load(open(manifest_path))["scenes"]:
        gltf = os.path.join(build, "scenes", "suite", entry["scene"])
        probe = os.path.join(build, "scenes", "suite", entry["probe"]) if entry.get("probe") else None
        try:
            with open(os.devnull, "w") as quiet:
                stderr, sys.stderr = sys.stderr, quiet
                try:
                    gltf_to_mitsuba.export(gltf, os.path.join(scratch, "try_" + entry["name"]), probe=probe)
                finally:
                    sys.stderr = stderr
        except gltf_to_mitsuba.ExportError as e:
            skipped.append((entry["name"], str(e).split(" (use")[0]))
            continue
        if entry.get("expect_black") or entry.get("delta_lights_only"):
            skipped.append((entry["name"], "a black or delta-lit image says nothing about agreement"))
            continue
        scenes.append(Scene(entry["name"], gltf, probe, width, height, spp))
    return scenes, skipped


# -- main ---------------------------------------------------------------------
def main():
    ap = argparse.ArgumentParser(description="Tessera vs Mitsuba 3 on the Cornell box and the suite's Lambertian scenes")
    ap.add_argument("--build", required=True, help="Tessera's build folder (bin/tessera-worker, scenes/)")
    ap.add_argument("--out", required=True, help="where results and cached references go")
    ap.add_argument("--quick", action="store_true", help="64x64 @ 64 spp (suite 32x32 @ 16), references 1024 spp")
    ap.add_argument("--width", type=int, help="Cornell box width (default 256)")
    ap.add_argument("--height", type=int)
    ap.add_argument("--spp", type=int)
    ap.add_argument("--suite-size", type=int, help="suite scenes' width and height (default 128)")
    ap.add_argument("--suite-spp", type=int, help="suite scenes' spp (default 64)")
    ap.add_argument("--scenes", help="comma-separated subset of cornell and the suite's names")
    ap.add_argument("--ref-spp", type=int)
    ap.add_argument("--ref-pass-spp", type=int)
    ap.add_argument("--repeat", type=int)
    ap.add_argument("--variants", default="llvm_ad_rgb,scalar_rgb",
                    help="Mitsuba variants, the first working one renders the references")
    ap.add_argument("--samplers", default="independent,stratified,multijitter,orthogonal,ldsampler",
                    help="Mitsuba samplers, each at equal spp; the best (process time x relMSE) is 'Mitsuba best'")
    ap.add_argument("--mis-heuristic", default="balance", choices=["balance", "power"],
                    help="Tessera's MIS heuristic (Mitsuba's 'path' uses the power heuristic)")
    ap.add_argument("--no-cache", action="store_true", help="re-render the references")
    a = ap.parse_args()
    a.samplers = a.samplers.split(",")
    q = a.quick
    width = a.width or (64 if q else 256)
    height = a.height or (64 if q else 256)
    spp = a.spp or (64 if q else 256)
    suite_size = a.suite_size or (32 if q else 128)
    suite_spp = a.suite_spp or (16 if q else 64)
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

    scenes = [Scene("cornell", gltf, None, width, height, spp)]
    suite, skipped = lambertian_suite(a.build, suite_size, suite_size, suite_spp, scratch)
    scenes += suite
    if a.scenes:
        wanted = a.scenes.split(",")
        scenes = [s for s in scenes if s.name in wanted]
    log("scenes: %s" % ", ".join(s.name for s in scenes))
    for name, why in skipped:
        log("  not exported: %s (%s)" % (name, why))

    gltf_to_mitsuba.export(gltf, os.path.join(scratch, "cornell"), width, height, spp)
    variants, notes = [], []
    for v in a.variants.split(","):
        try:
            check_variant(v, os.path.join(scratch, "cornell", "scene.xml"), env, scratch)
            variants.append(v)
        except RuntimeError as e:
            notes.append(str(e))
            log("note: variant %s left out: %s" % (v, e))
    if not variants:
        raise RuntimeError("no Mitsuba variant works: " + "; ".join(notes))
    log("Mitsuba variants: %s (references: %s)" % (", ".join(variants), variants[0]))

    results = []
    for sc in scenes:
        runs, agreement, loads, t_meta = compare_scene(sc, a, variants, env, scratch, refs, repeat, ref_spp, pass_spp)
        results.append((sc, runs, agreement, loads, t_meta))

    csv_path = os.path.join(a.out, "mitsuba_compare.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["scene", "renderer", "config", "run", "width", "height", "spp", "repeats", "process_s", "cpu_s",
                    "render_s", "warm_s", "wall_ratio_vs_mitsuba", "cpu_ratio_vs_mitsuba", "render_ratio_vs_mitsuba",
                    "ratio_against", "relmse", "relmse_raw", "ref_noise", "time_x_relmse_process",
                    "time_x_relmse_cpu", "time_x_relmse_render", "nonfinite", "ref_spp", "ref_mean_r", "ref_mean_g",
                    "ref_mean_b", "means_agreement_pct", "agreement_r_pct", "agreement_g_pct", "agreement_b_pct",
                    "agreement_se_pct", "means_agree", "refs_cross_relmse", "mitsuba_version", "loadavg_before",
                    "loadavg_after", "mitsuba_best"])
        for sc, runs, ag, (load_before, load_after), _ in results:
            for r in runs:
                mean = r["ref"].reshape(-1, 3).mean(0)
                w.writerow([sc.name, r["renderer"], r["config"], r["kind"], sc.width, sc.height, r["spp"], repeat,
                            "%.4f" % r["process_s"], "%.4f" % r["cpu_s"], "%.4f" % r["render_s"],
                            "" if r["warm_s"] is None else "%.4f" % r["warm_s"], "%.4f" % r["wall_ratio"],
                            "%.4f" % r["cpu_ratio"], "%.4f" % r["render_ratio"], r["vs"], "%.6e" % r["relmse"],
                            "%.6e" % r["relmse_raw"], "%.3e" % r["ref_noise"], "%.6e" % r["cost_process"],
                            "%.6e" % r["cost_cpu"], "%.6e" % r["cost_render"], r["nonfinite"], r["ref_meta"]["spp"],
                            "%.6f" % mean[0], "%.6f" % mean[1], "%.6f" % mean[2], "%.4f" % ag["image_pct"],
                            "%.4f" % ag["channel_pct"][0], "%.4f" % ag["channel_pct"][1],
                            "%.4f" % ag["channel_pct"][2], "%.4f" % max(ag["se_pct"]), int(ag["ok"]),
                            "%.4e" % ag["cross"], mi.__version__, load_before.split()[0], load_after.split()[0],
                            int(bool(r.get("best")))])
    log("")
    log("wrote %s" % csv_path)
    log("")
    log("summary (Tessera sobol/%s at N spp; wall = whole process, ratios Tessera/Mitsuba):" % a.mis_heuristic)
    for sc, runs, ag, _, _ in results:
        tess = runs[0]
        for v in variants:
            best = next(r for r in runs if r.get("best") and r["variant"] == v)
            eq = next(r for r in runs if r["kind"] == "equal time" and r["variant"] == v)
            log("  %-13s Mitsuba %s best (%s): Tessera wall x%.2f, CPU x%.2f at %d spp; time x relMSE x%.2f; "
                "relMSE at equal time %.2e vs %.2e (x%.2f)" % (
                    sc.name, v, best["sampler"], tess["process_s"] / best["process_s"], tess["cpu_s"] / best["cpu_s"],
                    sc.spp, tess["cost_process"] / max(best["cost_process"], 1e-300), tess["relmse"], eq["relmse"],
                    tess["relmse"] / max(eq["relmse"], 1e-300)))
        log("  %-13s means %+.3f%% (R %+.3f G %+.3f B %+.3f, SE %.3f%%): %s" % (
            sc.name, ag["image_pct"], *ag["channel_pct"], max(ag["se_pct"]), "agree" if ag["ok"] else "DISAGREE"))
    failed = [sc.name for sc, _, ag, _, _ in results if not ag["ok"]]
    if failed:
        log("converged means differ by more than %g%% on: %s" % (AGREEMENT_PCT, ", ".join(failed)))
        return 1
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
