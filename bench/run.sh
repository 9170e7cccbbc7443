#!/usr/bin/env bash
# The benchmarks: `make bench` runs `bench/run.sh BUILD`.
#   BENCH_QUICK=1       the few-minute version (smaller images, fewer samples)
#   BENCH_OUT=DIR       where results go (default BUILD/bench)
#   BENCH_SKIP_MITSUBA=1  only the render benchmark (no venv, no PyPI)
#   BENCH_BEFORE_WORKER=PATH  an older tessera-worker: step 1c side by side, and step 1d
# 1. tessera-bench-render: the bundled scenes at a fixed size/spp, against a raw
#    Embree loop tracing as many rays -> BENCH_OUT/render_bench.{txt,csv}
#    tessera-bench-probe: load time and bytes a texel of a 4096x2048 .hdr probe
#    (and a 2048x2048 angular one) it writes itself -> BENCH_OUT/probe_bench.txt
# 1c. bench/profile_share.py: the Cornell box and probe_scene + sky.hdr, one
#    thread: wall and CPU time (user+sys), callgrind instructions (whole
#    process and inside renderImage), and the shares of Embree, the sampler,
#    shading and other in the perf (cpu-clock) samples of the render window
#    -> BENCH_OUT/profile_share.{txt,csv}. With BENCH_BEFORE_WORKER=PATH (an
#    older tessera-worker) the same for it, side by side (after/before), and
#    1d. bench/compare_builds.py --before PATH --after BUILD's worker: the
#    images of both on the suite -> BENCH_OUT/compare_builds.{txt,csv}
# 2. bench/mitsuba/compare.py: Tessera vs Mitsuba 3 (llvm_ad_rgb and scalar_rgb)
#    on the Cornell box and the suite's Lambertian scenes, at equal spp and at
#    equal time, relMSE against each one's converged reference, converged means
#    within 1% -> BENCH_OUT/mitsuba_compare.{txt,csv}, mitsuba_compare_SCENE.png,
#    references cached in BENCH_OUT/refs
# 3. bench/accuracy/run_suite.py: the speed-against-accuracy suite
# 4. bench/service_bench.py: service overhead, first preview, server RSS
# 5. bench/farm_bench.py: embedded vs Redis samples/s with 1 and 2 workers
# 6. bench/adaptive_bench.py: target-error rendering (issue 15): error against
#    time uniform vs adaptive, honesty of the error estimate, no bias from
#    stopping, against Mitsuba best (skipped with BENCH_SKIP_MITSUBA=1)
#    -> BENCH_OUT/adaptive_summary.md, adaptive.csv, adaptive/*.png
# Exits non-zero if any part fails. Timings are only as quiet as the machine:
# the load average is printed with them.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(realpath -m "${1:-build}")
OUT=$(realpath -m "${BENCH_OUT:-$BUILD/bench}")
QUICK=${BENCH_QUICK:-0}
[ -n "$QUICK" ] || QUICK=0
mkdir -p "$OUT"

bin=$BUILD/bin/tessera-bench-render
for f in "$bin" "$BUILD/bin/tessera-bench-probe" "$BUILD/bin/tessera-worker" "$BUILD/scenes/cornell.gltf"; do
  [ -e "$f" ] || { echo "bench/run.sh: missing $f (build first: make build BUILD=...)" >&2; exit 1; }
done
quick=()
[ "$QUICK" = 0 ] || quick=(--quick)
echo "== Tessera benchmarks ($([ "$QUICK" = 0 ] && echo full || echo quick)), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"

status=0
echo "== 1. render benchmark: path tracer vs raw Embree"
if ! "$bin" --scenes "$BUILD/scenes" "${quick[@]}" --csv "$OUT/render_bench.csv" 2>&1 | tee "$OUT/render_bench.txt"; then
  echo "bench/run.sh: render benchmark FAILED" >&2
  status=1
fi

echo "== 1b. light probe load and memory"
if ! "$BUILD/bin/tessera-bench-probe" --dir "$OUT" "${quick[@]}" 2>&1 | tee "$OUT/probe_bench.txt"; then
  echo "bench/run.sh: probe benchmark FAILED" >&2
  status=1
fi

echo "== 1c. profile: time, instructions, where the CPU goes (bench/profile_share.py)"
before=${BENCH_BEFORE_WORKER:-}
if [ -n "$before" ] && [ ! -x "$before" ]; then
  echo "bench/run.sh: BENCH_BEFORE_WORKER=$before is not an executable" >&2
  status=1
  before=
fi
if [ "$QUICK" = 0 ]; then
  prof=(--size 128 --spp 32 --repeat 3 --callgrind --callgrind-size 32 --callgrind-spp 4)
else
  prof=(--size 64 --spp 16 --repeat 1 --callgrind --callgrind-size 16 --callgrind-spp 2)
fi
[ -z "$before" ] || prof+=(--before "$before")
rm -f "$OUT/profile_share.csv" "$OUT/profile_share.txt"
for spec in "cornell.gltf:" "probe_scene.glb:sky.hdr"; do
  scene=${spec%%:*} probe=${spec#*:}
  probe_arg=()
  [ -z "$probe" ] || probe_arg=(--probe "$BUILD/scenes/$probe")
  if ! /usr/bin/python3 "$root/bench/profile_share.py" --worker "$BUILD/bin/tessera-worker" \
      --scene "$BUILD/scenes/$scene" "${probe_arg[@]}" "${prof[@]}" --csv "$OUT/profile_share.csv" \
      2>&1 | tee -a "$OUT/profile_share.txt"; then
    echo "bench/run.sh: profile of $scene FAILED" >&2
    status=1
  fi
done

if [ -n "$before" ]; then
  echo "== 1d. before/after images: $before against $BUILD/bin/tessera-worker (bench/compare_builds.py)"
  if ! /usr/bin/python3 "$root/bench/compare_builds.py" --before "$before" --after "$BUILD/bin/tessera-worker" \
      --scenes "$BUILD/scenes" --out "$OUT" --refs "$OUT/compare_refs" "${quick[@]}"; then
    echo "bench/run.sh: before/after comparison FAILED" >&2
    status=1
  fi
fi

if [ "${BENCH_SKIP_MITSUBA:-0}" = 1 ]; then
  echo "== 2. Mitsuba comparison skipped (BENCH_SKIP_MITSUBA=1)"
else
  echo "== 2. Tessera vs Mitsuba 3 (Cornell box, the suite's Lambertian scenes)"
  if ! "$root/bench/mitsuba/setup_venv.sh"; then
    echo "bench/run.sh: cannot set up bench/.venv (python3-venv and PyPI are needed; BENCH_SKIP_MITSUBA=1 skips this part)" >&2
    status=1
  elif ! "$root/bench/.venv/bin/python" "$root/bench/mitsuba/compare.py" --build "$BUILD" --out "$OUT" "${quick[@]}" \
      2>&1 | tee "$OUT/mitsuba_compare.txt"; then
    echo "bench/run.sh: Mitsuba comparison FAILED" >&2
    status=1
  fi
fi

echo
echo "== summary (load average now $(cut -d' ' -f1-3 /proc/loadavg))"
if [ -s "$OUT/render_bench.csv" ]; then
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    { printf "  %-19s %-11s %4dx%-4d %3d spp %8.1f ms %6.3f Mpaths/s %6.2f Mrays/s  raw Embree %6.2f Mrays/s  efficiency %5.1f%% (CPU time %5.1f%%; of raw packets %5.1f%%)\n",
        $c["scene"], $c["sampler"], $c["width"], $c["height"], $c["spp"], $c["render_ms"], $c["mpaths_per_s"],
        $c["mrays_per_s"], $c["raw_mix_mrays_s"], 100 * $c["efficiency"], 100 * $c["efficiency_cpu"],
        100 * $c["efficiency_packets8"] }' "$OUT/render_bench.csv"
fi
if [ -s "$OUT/probe_bench.txt" ]; then
  sed -n 's/^\(latlong\|angular\) /  probe &/p' "$OUT/probe_bench.txt"
fi
if [ -s "$OUT/profile_share.csv" ]; then
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    { printf "  profile %-16s %-6s %4dx%-4d %3d spp wall %7.3f s CPU %7.3f s  Ir %s (render %s)  embree %5.1f%% sampler %5.1f%% shading %5.1f%% other %5.1f%%\n",
        $c["scene"], $c["build"], $c["size"], $c["size"], $c["spp"], $c["wall_s"], $c["cpu_s"],
        ($c["callgrind_ir"] == "" ? "n/a" : $c["callgrind_ir"]), ($c["callgrind_ir_render"] == "" ? "n/a" : $c["callgrind_ir_render"]),
        100 * $c["embree_share"], 100 * $c["sampler_share"], 100 * $c["shading_share"], 100 * $c["other_share"] }' "$OUT/profile_share.csv"
fi
if [ -n "${BENCH_BEFORE_WORKER:-}" ] && [ -s "$OUT/compare_builds.txt" ]; then
  grep '^summary:' "$OUT/compare_builds.txt" | sed 's/^/  before\/after images: /'
fi
if [ -s "$OUT/mitsuba_compare.csv" ] && [ "${BENCH_SKIP_MITSUBA:-0}" != 1 ]; then
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
    { printf "  %-12s %-8s %-34s %-10s %5d spp  wall %7.2f s (x%5.2f %s), CPU %7.2f s  relMSE %.2e%s\n",
        $c["scene"], $c["renderer"], $c["config"], $c["run"], $c["spp"], $c["process_s"], $c["wall_ratio_vs_mitsuba"],
        $c["ratio_against"], $c["cpu_s"], $c["relmse"], ($c["mitsuba_best"] == 1 ? "  <- Mitsuba best" : ""); a[$c["scene"]] = $c["means_agreement_pct"] }
    END { for (s in a) printf "  converged image means, Tessera vs Mitsuba, %s: %+.3f%%\n", s, a[s] }' "$OUT/mitsuba_compare.csv"
fi

# 3. The speed-against-accuracy suite: every strategy on the suite scenes
#    -> BENCH_OUT/accuracy.csv, accuracy_summary.md, accuracy/*.png, references/
#    (bench/accuracy/run_suite.py; it runs itself in bench/.venv when it can).
echo "== 3. speed against accuracy (bench/accuracy/run_suite.py)"
if ! /usr/bin/python3 "$root/bench/accuracy/run_suite.py" --build "$BUILD" --out "$OUT" "${quick[@]}" 2>&1 | tee "$OUT/accuracy.txt"; then
  echo "bench/run.sh: speed-against-accuracy suite FAILED" >&2
  status=1
fi
# 4. The service: overhead against the offline render, first preview, server memory.
echo "== 4. the render service (bench/service_bench.py)"
if ! /usr/bin/python3 "$root/bench/service_bench.py" "$BUILD" --out "$OUT" "${quick[@]}" 2>&1 | tee "$OUT/service_bench.txt"; then
  echo "bench/run.sh: service benchmark FAILED" >&2
  status=1
fi
# 5. The farm: embedded queue against Redis Streams, 1 and 2 one-thread workers.
echo "== 5. the farm (bench/farm_bench.py)"
if ! /usr/bin/python3 "$root/bench/farm_bench.py" "$BUILD" --out "$OUT" "${quick[@]}" 2>&1 | tee "$OUT/farm_bench.txt"; then
  echo "bench/run.sh: farm benchmark FAILED" >&2
  status=1
fi
# 6. Target-error rendering: uniform vs adaptive, the estimate's honesty, bias, Mitsuba.
echo "== 6. target-error rendering (bench/adaptive_bench.py)"
if ! /usr/bin/python3 "$root/bench/adaptive_bench.py" --build "$BUILD" --out "$OUT" "${quick[@]}" 2>&1 | tee "$OUT/adaptive.txt"; then
  echo "bench/run.sh: target-error benchmark FAILED" >&2
  status=1
fi
echo "results in $OUT"
exit $status
