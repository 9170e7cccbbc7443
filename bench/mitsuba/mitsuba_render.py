#!/usr/bin/env python3
"""Renders a Mitsuba 3 scene written by gltf_to_mitsuba.py and reports its
timings as one JSON line on stdout (the comparison script runs it as its own
process, so that its wall time is measured like Tessera's).

  --passes K   renders K passes of --spp samples with seeds seed, seed+1, ...
               and writes their mean (a reference image) plus, with --variance,
               the variance of that mean estimated from the spread of the
               passes (float64 .npy), which the comparison uses to take the
               reference's own noise out of relMSE.
  --warm       renders once more after the timed render(s) and reports that
               time too (Dr.Jit kernels compiled and cached: the steady state).

Timings: load_s (mi.load_file), render_s (mi.render + evaluation to a numpy
array, all passes), first_pass_s, warm_s. Environment: DRJIT_LIBLLVM_PATH must
name a libLLVM for the llvm_* variants (run_compare.sh sets it).

usage: mitsuba_render.py SCENE.xml -o OUT.exr [--variant V] [--spp N] [--seed S]
                         [--width W] [--height H] [--passes K] [--variance OUT.npy] [--warm]
                         [--sampler independent|stratified|multijitter|orthogonal|ldsampler]
"""
import argparse
import json
import os
import sys
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sampler", default="independent",
                    help="independent, stratified, multijitter, orthogonal or ldsampler")
    ap.add_argument("--width", type=int, default=256)
    ap.add_argument("--height", type=int, default=256)
    ap.add_argument("--passes", type=int, default=1)
    ap.add_argument("--variance")
    ap.add_argument("--warm", action="store_true")
    a = ap.parse_args()

    t_start = time.perf_counter()
    import numpy as np
    import mitsuba as mi
    mi.set_variant(a.variant)
    import drjit as dr
    t_import = time.perf_counter()

    scene = mi.load_file(a.scene, spp=a.spp, width=a.width, height=a.height, seed=a.seed, sampler=a.sampler)
    t_load = time.perf_counter()
    # The samplers round sample_count (to a square, a prime's square, a power
    # of two): the spp actually rendered is reported beside the asked-for one.
    actual_spp = scene.sensors()[0].sampler().sample_count()

    def render(seed):
        img = mi.render(scene, spp=a.spp, seed=seed)
        out = np.array(img, dtype=np.float64)  # forces evaluation
        dr.sync_thread()
        return out

    mean = m2 = None
    first = None
    t0 = time.perf_counter()
    for k in range(a.passes):
        img = render(a.seed + k)
        if first is None:
            first = time.perf_counter() - t0
        if mean is None:
            mean, m2 = np.zeros_like(img), np.zeros_like(img)
        delta = img - mean  # Welford
        mean += delta / (k + 1)
        m2 += delta * (img - mean)
    render_s = time.perf_counter() - t0
    warm_s = None
    if a.warm:
        t1 = time.perf_counter()
        render(a.seed + a.passes + 7919)
        warm_s = time.perf_counter() - t1

    mi.Bitmap(mean.astype(np.float32)).write(a.output)
    if a.variance:
        var_of_mean = m2 / (a.passes - 1) / a.passes if a.passes > 1 else np.full_like(mean, np.nan)
        np.save(a.variance, var_of_mean)
    print(json.dumps({"variant": a.variant, "sampler": a.sampler, "mitsuba": mi.__version__, "spp": a.spp, "actual_spp": int(actual_spp), "passes": a.passes,
                      "width": a.width, "height": a.height, "import_s": t_import - t_start,
                      "load_s": t_load - t_import, "render_s": render_s, "first_pass_s": first,
                      "warm_s": warm_s, "threads": dr.thread_count() if hasattr(dr, "thread_count") else None,
                      "nonfinite": int(np.count_nonzero(~np.isfinite(mean)))}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
