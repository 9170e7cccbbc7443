#!/usr/bin/env bash
# Runs libFuzzer targets of a TESSERA_FUZZ build one after another, each for
# SECONDS, from its seed corpus (tests/fuzz/corpus/TARGET, read only) and the
# corpus it grew in BUILD/fuzz/corpus/TARGET. A crash, leak, timeout or
# out-of-memory input lands in BUILD/fuzz/artifacts/TARGET/; the script goes
# on with the next target and fails at the end if any target failed.
#   run_fuzzers.sh BUILD SECONDS TARGET...
# FUZZ_SEED: libFuzzer's -seed (0: a new one each run); FUZZ_FRESH=1 starts
# from the seeds alone (the smoke run, so that it does not depend on earlier runs).
set -uo pipefail
build=$1 seconds=$2
shift 2
source_dir=$(cd "$(dirname "$0")" && pwd)
failed=()
for target in "$@"; do
  work="$build/fuzz/corpus/$target" artifacts="$build/fuzz/artifacts/$target"
  [ "${FUZZ_FRESH:-0}" = 1 ] && rm -rf "$work"
  mkdir -p "$work" "$artifacts"
  echo "== $target: ${seconds}s"
  # -timeout: one input taking 20 s is a hang (the validator gets 120 s for a
  # whole upload); -rss_limit_mb: the seeds decode to kilobytes, 2.5 GB is a leak or a bomb.
  # Leaks are matched to lsan.supp by their whole stack, which the fast
  # unwinder loses in the uninstrumented libraries (OpenImageIO's PNG reader,
  # which fuzz_image_parity runs beside tessera-validate's decoders).
  unwind=1
  case $target in fuzz_gltf_loader|fuzz_image_parity) unwind=0;; esac
  if ! ASAN_OPTIONS=detect_leaks=1:fast_unwind_on_malloc=$unwind LSAN_OPTIONS=suppressions=$source_dir/lsan.supp \
      UBSAN_OPTIONS=print_stacktrace=1 "$build/bin/$target" -max_total_time="$seconds" -seed="${FUZZ_SEED:-0}" -timeout=20 -rss_limit_mb=2560 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts/" "$work" "$source_dir/corpus/$target" \
      > "$build/fuzz/$target.log" 2>&1; then
    failed+=("$target")
    echo "FAILED: $target (log $build/fuzz/$target.log, inputs in $artifacts/)"
    tail -40 "$build/fuzz/$target.log"
  else
    grep -E "^stat::number_of_executed_units|^#[0-9]+.*DONE" "$build/fuzz/$target.log" | tail -2
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzzing found problems in: ${failed[*]}"
  echo "each input: fix the code, then copy it to tests/fuzz/regressions/TARGET/ (make test replays it)"
  exit 1
fi
echo "fuzzing: no findings in $*"
