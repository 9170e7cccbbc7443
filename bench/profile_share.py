#!/usr/bin/env python3
"""Where a render's CPU time goes: Embree, the sampler, shading, other.

usage: profile_share.py --worker BIN [--before OLD_BIN] --scene SCENE.(gltf|glb) [--probe P]
                        [--size 64] [--spp 16] [--threads 1] [--repeat 1]
                        [--callgrind] [--callgrind-size 16] [--callgrind-spp 4]
                        [--csv FILE] [--label NAME] [--keep DIR]
                        [--render-symbol REGEX] [--render-function REGEX]

For each binary (--worker, and --before if given, side by side with the
ratio after/before), `BIN render SCENE [--probe P] --width S --height S
--spp N --threads T --quiet -o out.exr`:

  wall s, CPU s   best of --repeat plain runs (no profiler): wall clock of the
                  whole process, and user + sys from the child's resource usage
                  (os.wait4); render s is the worker's own render time (its
                  summary line, without loading)
  shares          `perf record -e cpu-clock -c 100000` (a sample every 100 us
                  of CPU, software clock: this runs where no hardware cycle
                  counter is exposed), read back with `perf script`. Only the
                  render window counts: from the first to the last sample in
                  the per-tile render loop (--render-symbol, TileTracer::);
                  start-up (for a probe scene mostly the dynamic linking of
                  OpenImageIO's libraries), loading, the BVH build and the
                  EXR write fall outside it and are reported as "outside
                  render ms" (no sample in the loop: the whole process, said
                  so). Each sample in the window goes in one class by its DSO
                  and symbol (what `perf report --sort dso,sym` shows):
                    embree   the DSO is libembree*.so (the build links Embree
                             as a shared library: its internals are stripped
                             and show as raw addresses inside it); were it
                             linked statically (the worker needs no
                             libembree*: readelf -d), symbols embree::* / rtc*
                             and addresses the worker's symbol table does not
                             name
                    sampler  symbols containing "Sampler::" (Sampler,
                             PixelSampler) or "scrambled_sobol"
                    shading  every other tessera:: symbol (the integrator,
                             BSDFs, lights, scene queries, packet set-up)
                    other    the rest: libm (__sincos_fma, atan2 ...), libc,
                             libstdc++, TBB, the kernel, the worker's
                             non-tessera symbols (std:: instantiations)
                  Shares are by symbol: code the compiler inlined counts for
                  the function it was inlined into (a sampler call inlined into
                  TileTracer::trace is shading). "CPU ms" = samples x 0.1 ms.
  callgrind Ir    with --callgrind: instructions executed
                  (`valgrind --tool=callgrind --trace-children=yes`) for one
                  image at --callgrind-size / --callgrind-spp, 1 thread: the
                  process's "totals" (start-up, loading and the EXR write
                  included, as in the timings) and, from `callgrind_annotate
                  --inclusive=yes`, those inside tessera::renderImage
                  (--render-function): deterministic, so the figures a noisy
                  machine cannot blur. About 50x slower than a plain render
                  (a probe scene: ~25 s, valgrind loading OpenImageIO).

A tool that is missing (perf, valgrind) or refused (perf_event_paranoid)
leaves its rows "n/a" with the reason; the script still exits 0. Exit 2 if a
render fails. Standard library only.
"""
import argparse
import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

PERIOD_NS = 100000  # cpu-clock sample period: 0.1 ms
CLASSES = ["embree", "sampler", "shading", "other"]
SUMMARY_RE = re.compile(r"rendered (\d+)x(\d+) at (\d+) spp \(([\w-]+)\) in ([\d.]+) s")
HEX_RE = re.compile(r"^0x[0-9a-f]+$")


def render_cmd(worker, args, size, spp, threads, out, quiet=True):
    cmd = [worker, "render", args.scene]
    if args.probe:
        cmd += ["--probe", args.probe]
    cmd += ["--width", str(size), "--height", str(size), "--spp", str(spp), "--threads", str(threads), "-o", out]
    if quiet:
        cmd.append("--quiet")
    return cmd


def run_timed(cmd):
    """(wall s, user+sys s of the child, stderr)"""
    err = tempfile.TemporaryFile()
    t0 = time.monotonic()
    try:
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
    except OSError as e:
        raise RuntimeError("%s: %s" % (" ".join(cmd), e))
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.monotonic() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    err.seek(0)
    text = err.read().decode("utf-8", "replace")
    if p.returncode != 0:
        raise RuntimeError("%s failed (%d): %s" % (" ".join(cmd), p.returncode, text.strip()[-500:]))
    return wall, ru.ru_utime + ru.ru_stime, text


def embree_is_shared(worker):
    try:
        p = subprocess.run(["readelf", "-d", worker], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    except OSError:
        return None  # unknown (no binutils): decided from the samples' DSOs
    if p.returncode != 0 or "NEEDED" not in p.stdout:
        return None  # not an ELF executable (a wrapper script?): decided from the samples' DSOs
    return "libembree" in p.stdout


def classify(dso, sym, worker_bases, shared):
    base = os.path.basename(dso)
    if base.startswith("libembree"):
        return "embree"
    name = sym
    # A template function's demangled name may begin with its return type.
    m = re.match(r"^[\w:<>,*& ]+? (tessera::.*)$", name)
    if m and not name.startswith("tessera::"):
        name = m.group(1)
    if "embree::" in name or re.match(r"^rtc[A-Z]", name):
        return "embree"
    if "Sampler::" in name or "scrambled_sobol" in name:
        return "sampler"
    if name.startswith("tessera::"):
        return "shading"
    if base in worker_bases and HEX_RE.match(name) and shared is False:
        return "embree"  # statically linked, stripped Embree code inside the worker
    return "other"


SCRIPT_RE = re.compile(r"^\s*(\d+\.\d+):\s+([0-9a-f]+)\s+(.*) \(([^()]*)\)$")


def perf_shares(worker, args, tmp):
    """Per class the samples inside the render window, and the samples outside it; or (None, reason)."""
    if not shutil.which("perf"):
        return None, "perf not installed (Debian: linux-perf)"
    data = os.path.join(tmp, "perf.data")
    cmd = ["perf", "record", "-q", "-e", "cpu-clock", "-c", str(PERIOD_NS), "-o", data, "--"] + \
        render_cmd(worker, args, args.size, args.spp, args.threads, os.path.join(tmp, "perf.exr"))
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0 or not os.path.exists(data):
        return None, "perf record failed (%d): %s" % (p.returncode, p.stderr.strip()[-300:])
    rep = subprocess.run(["perf", "script", "-i", data, "-F", "time,ip,sym,dso"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    if rep.returncode != 0:
        return None, "perf script failed (%d): %s" % (rep.returncode, rep.stderr.strip()[-300:])
    samples = []
    for line in rep.stdout.splitlines():
        m = SCRIPT_RE.match(line)
        if m:
            sym = m.group(3).strip()
            samples.append((float(m.group(1)), "0x" + m.group(2) if sym == "[unknown]" else sym, m.group(4)))
    if not samples:
        return None, "perf recorded no samples"
    # The render window: from the first to the last sample in the per-tile
    # render loop; start-up, loading (glTF, probe, BVH build) and the EXR
    # write fall outside it.
    marker = re.compile(args.render_symbol)
    hits = [t for t, sym, _ in samples if marker.search(sym)]
    window = (min(hits), max(hits)) if hits else None
    shared = embree_is_shared(worker)
    if shared is None:
        shared = any(os.path.basename(d).startswith("libembree") for _, _, d in samples)
    wbase = {os.path.basename(worker), os.path.basename(os.path.realpath(worker)), "tessera-worker"}
    counts = {c: 0 for c in CLASSES}
    by_sym = {}
    total = unresolved = outside = 0
    for t, sym, dso in samples:
        if window and not window[0] <= t <= window[1]:
            outside += 1
            continue
        c = classify(dso, sym, wbase, shared)
        counts[c] += 1
        total += 1
        if os.path.basename(dso) in wbase and HEX_RE.match(sym):
            unresolved += 1
        key = (c, sym if not HEX_RE.match(sym) else "[%s]" % os.path.basename(dso))
        by_sym[key] = by_sym.get(key, 0) + 1
    top = {c: sorted(((n, s) for (k, s), n in by_sym.items() if k == c), reverse=True)[:3] for c in CLASSES}
    return {"counts": counts, "total": total, "unresolved": unresolved, "shared": shared, "top": top,
            "outside": outside, "window_s": (window[1] - window[0]) if window else None}, None


def callgrind_ir(worker, args, tmp):
    """(total Ir, Ir inside the render loop's function or None), or (None, reason)."""
    if not shutil.which("valgrind"):
        return None, "valgrind not installed"
    # --trace-children: a wrapper script that execs the worker is followed
    # into it; of the output files (one a process) the largest is the render's.
    cmd = ["valgrind", "--tool=callgrind", "--trace-children=yes",
           "--callgrind-out-file=" + os.path.join(tmp, "callgrind.out.%p")] + \
        render_cmd(worker, args, args.callgrind_size, args.callgrind_spp, 1, os.path.join(tmp, "cg.exr"))
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        return None, "callgrind failed (%d): %s" % (p.returncode, p.stderr.strip()[-300:])
    total, out = None, None
    for name in os.listdir(tmp):
        if not name.startswith("callgrind.out."):
            continue
        with open(os.path.join(tmp, name)) as f:
            for line in f:
                if line.startswith(("totals:", "summary:")):
                    n = int(line.split()[1])
                    if total is None or n > total:
                        total, out = n, os.path.join(tmp, name)
                    break
    if total is None:
        return None, "no totals line in the callgrind output"
    shutil.copy(out, os.path.join(tmp, "callgrind.out"))
    render = None
    if shutil.which("callgrind_annotate"):
        a = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", out],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        marker = re.compile(args.render_function)
        for line in a.stdout.splitlines():
            m = re.match(r"^\s*([\d,]+)\s+(?:\([^)]*\)\s+)?(.*)$", line)
            if m and marker.search(m.group(2)):
                render = max(render or 0, int(m.group(1).replace(",", "")))
    return (total, render), None


def measure(worker, args):
    r = {"worker": worker}
    tmp = tempfile.mkdtemp(prefix="tessera-profile-")
    try:
        best = None
        for _ in range(args.repeat):
            wall, cpu, err = run_timed(render_cmd(worker, args, args.size, args.spp, args.threads,
                                                  os.path.join(tmp, "plain.exr"), quiet=False))
            m = SUMMARY_RE.search(err)
            render_s = float(m.group(5)) if m else None
            if best is None or wall < best[0]:
                best = (wall, cpu, render_s)
            r["cpu_s"] = min(r.get("cpu_s", cpu), cpu)
        r["wall_s"], r["render_s"] = best[0], best[2]
        r["perf"], r["perf_why"] = perf_shares(worker, args, tmp)
        if args.callgrind:
            r["ir"], r["ir_why"] = callgrind_ir(worker, args, tmp)
        if args.keep:
            os.makedirs(args.keep, exist_ok=True)
            for f in ("perf.data", "callgrind.out"):
                if os.path.exists(os.path.join(tmp, f)):
                    shutil.copy(os.path.join(tmp, f), os.path.join(args.keep, "%s.%s" % (
                        f, "before" if worker == args.before else "after")))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return r


def cells(r):
    """name -> (value, text)"""
    out = {"wall s": (r["wall_s"], "%.3f" % r["wall_s"]),
           "CPU s (user+sys)": (r["cpu_s"], "%.3f" % r["cpu_s"]),
           "render s (worker's own)": (r["render_s"], "%.3f" % r["render_s"] if r["render_s"] is not None else "n/a")}
    if "ir" in r:
        total, render = r["ir"] if r["ir"] else (None, None)
        out["callgrind Ir, process"] = (total, "{:,}".format(total) if total is not None else "n/a")
        out["callgrind Ir, render"] = (render, "{:,}".format(render) if render is not None else "n/a")
    p = r["perf"]
    for c in CLASSES:
        if p:
            n = p["counts"][c]
            out["%s share" % c] = (n / p["total"], "%5.1f%%  %7.1f ms" % (100.0 * n / p["total"],
                                                                      n * PERIOD_NS / 1e6))
            out["%s ms" % c] = (n * PERIOD_NS / 1e6, None)
        else:
            out["%s share" % c] = (None, "n/a")
    if p:
        out["perf samples, render"] = (p["total"], "%d" % p["total"])
        out["outside render ms"] = (p["outside"] * PERIOD_NS / 1e6, "%.1f" % (p["outside"] * PERIOD_NS / 1e6))
    return out


def short(sym):
    return sym.replace("(anonymous namespace)::", "")[:40]


def report(args, after, before):
    label = args.label or os.path.basename(args.scene)
    head = "== profile %s%s: %dx%d @ %d spp, %d thread(s), best of %d%s" % (
        label, " + " + os.path.basename(args.probe) if args.probe else "", args.size, args.size, args.spp,
        args.threads, args.repeat,
        ", callgrind at %dx%d @ %d spp" % (args.callgrind_size, args.callgrind_size, args.callgrind_spp)
        if args.callgrind else "")
    print(head)
    ca = cells(after)
    cb = cells(before) if before else None
    if before:
        print("  %-24s %-22s %-22s %s" % ("", "after", "before", "after/before"))
    for name, (v, text) in ca.items():
        if text is None:
            continue
        if not before:
            print("  %-24s %s" % (name, text))
            continue
        bv, btext = cb.get(name, (None, "n/a"))
        if name.endswith(" share"):  # compare the class's CPU time, not its share
            v, bv = ca[name.replace("share", "ms")][0] if after["perf"] else None, \
                cb[name.replace("share", "ms")][0] if before["perf"] else None
        rt = "%.3f" % (v / bv) if isinstance(v, (int, float)) and isinstance(bv, (int, float)) and bv else "n/a"
        print("  %-24s %-22s %-22s %s" % (name, text, btext, rt))
    for r, who in ((after, "after"), (before, "before")):
        if not r:
            continue
        if not r["perf"]:
            print("  %s: shares n/a: %s" % (who, r["perf_why"]))
        else:
            p = r["perf"]
            print("  %s: %s; Embree %s; unresolved addresses in the worker %.1f%%; top: %s" % (
                who, "render window %.3f s (%s)" % (p["window_s"], args.render_symbol) if p["window_s"] is not None
                else "NO samples in %s: shares over the whole process" % args.render_symbol,
                "shared (libembree DSO)" if p["shared"] else "static (embree::/rtc* and unnamed worker code)",
                100.0 * p["unresolved"] / p["total"],
                "; ".join("%s %s" % (c, ", ".join("%s %.1f%%" % (short(s), 100.0 * n / p["total"])
                                                  for n, s in p["top"][c][:2])) for c in CLASSES if p["top"][c])))
        if "ir" in r and r["ir"] is None:
            print("  %s: callgrind n/a: %s" % (who, r["ir_why"]))
    if args.csv:
        new = not os.path.exists(args.csv) or os.path.getsize(args.csv) == 0
        fields = ["scene", "probe", "build", "worker", "size", "spp", "threads", "wall_s", "cpu_s", "render_s",
                  "callgrind_size", "callgrind_spp", "callgrind_ir", "callgrind_ir_render", "perf_samples",
                  "outside_render_ms"] + \
            ["%s_share" % c for c in CLASSES] + ["%s_ms" % c for c in CLASSES]
        with open(args.csv, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            if new:
                w.writeheader()
            for r, who in ((after, "after"), (before, "before")):
                if not r:
                    continue
                p = r["perf"]
                row = {"scene": label, "probe": os.path.basename(args.probe) if args.probe else "", "build": who,
                       "worker": r["worker"], "size": args.size, "spp": args.spp, "threads": args.threads,
                       "wall_s": "%.4f" % r["wall_s"], "cpu_s": "%.4f" % r["cpu_s"],
                       "render_s": r["render_s"] if r["render_s"] is not None else "",
                       "callgrind_size": args.callgrind_size if args.callgrind else "",
                       "callgrind_spp": args.callgrind_spp if args.callgrind else "",
                       "callgrind_ir": r["ir"][0] if r.get("ir") else "",
                       "callgrind_ir_render": r["ir"][1] if r.get("ir") and r["ir"][1] is not None else "",
                       "perf_samples": p["total"] if p else "",
                       "outside_render_ms": "%.1f" % (p["outside"] * PERIOD_NS / 1e6) if p else ""}
                for c in CLASSES:
                    row["%s_share" % c] = "%.4f" % (p["counts"][c] / p["total"]) if p else ""
                    row["%s_ms" % c] = "%.1f" % (p["counts"][c] * PERIOD_NS / 1e6) if p else ""
                w.writerow(row)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", required=True, help="the tessera-worker to profile (the 'after' build)")
    ap.add_argument("--before", help="an older tessera-worker, shown side by side with ratios after/before")
    ap.add_argument("--scene", required=True)
    ap.add_argument("--probe")
    ap.add_argument("--label", help="name in the report (default the scene's file name)")
    ap.add_argument("--size", type=int, default=64, help="image width = height (default 64)")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--threads", type=int, default=1,
                    help="render threads (default 1: CPU time is then work, with no idle TBB spinning)")
    ap.add_argument("--repeat", type=int, default=1, help="plain timed runs, the best one reported")
    ap.add_argument("--callgrind", action="store_true", help="also count instructions with callgrind (slow)")
    ap.add_argument("--callgrind-size", type=int, default=16)
    ap.add_argument("--callgrind-spp", type=int, default=4)
    ap.add_argument("--render-symbol", default=r"TileTracer::",
                    help="regex of the per-tile render loop's symbol: its first and last perf samples bound the "
                         "render window (default TileTracer::)")
    ap.add_argument("--render-function", default=r"(^|:)tessera::renderImage\(",
                    help="regex of the function whose inclusive callgrind Ir is the render's "
                         "(default tessera::renderImage)")
    ap.add_argument("--csv", help="append a row per build to this CSV")
    ap.add_argument("--keep", help="keep perf.data and callgrind.out here")
    args = ap.parse_args()
    for f in [args.worker, args.before, args.scene, args.probe]:
        if f and not os.path.exists(f):
            print("profile_share: missing %s" % f, file=sys.stderr)
            return 2
    args.worker = os.path.abspath(args.worker)
    if args.before:
        args.before = os.path.abspath(args.before)
    try:
        after = measure(args.worker, args)
        before = measure(args.before, args) if args.before else None
    except RuntimeError as e:
        print("profile_share: %s" % e, file=sys.stderr)
        return 2
    report(args, after, before)
    return 0


if __name__ == "__main__":
    sys.exit(main())
