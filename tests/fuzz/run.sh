#!/usr/bin/env bash
# Fuzzes every target for SECONDS each, two at a time (one per core), from the corpora
# seed.sh builds; a crash, a timeout (an input over 5 s) or an input that takes the
# process past 1 GiB of memory fails the run, and the input is left in
# tests/fuzz/artifacts/<target>/. Each target's last libFuzzer line (runs, exec/s,
# coverage) is printed at the end; the full logs are in tests/fuzz/logs/.
# With FACEBAKE_FUZZ_FIXED=1 (what .ci/run does) each target runs a fixed number of inputs
# from a fixed seed, SECONDS only capping the time: the same inputs on every run, so CI
# passes or fails on the code, not on what one random campaign happened to reach (a
# slower machine runs a prefix of the same inputs). Without it: a random seed, SECONDS each.
# Usage: bash tests/fuzz/run.sh [SECONDS] [TARGET...]   (needs cargo-fuzz; docs/fuzzing.md)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/../.."
secs="${1:-30}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(trc c3d csv gltf obj recipe marker_map eval_recipe livelink)
export RUSTC_BOOTSTRAP=1
# Release code with overflow checks and debug assertions on; no sanitizer (safe Rust: a
# bug shows as a panic, an abort, a timeout or memory, which libFuzzer catches).
flags=(--fuzz-dir tests/fuzz -O -a -s none)
[ -d tests/fuzz/corpus ] || bash tests/fuzz/seed.sh
cargo fuzz build "${flags[@]}"
mkdir -p tests/fuzz/logs
 # Inputs per target in the fixed mode: about 30 s of each on a 2-core AMD EPYC.
declare -A fixed_runs=([trc]=200000 [c3d]=300000 [csv]=100000 [gltf]=15000 [obj]=50000
  [recipe]=500000 [marker_map]=200000 [eval_recipe]=100000 [livelink]=100000)
run_one() {
  local t="$1"
  local extra=()
  if [ "${FACEBAKE_FUZZ_FIXED:-0}" = 1 ]; then
    extra=(-seed=1 -runs="${fixed_runs[$t]}")
  fi
  mkdir -p "tests/fuzz/corpus/$t" "tests/fuzz/artifacts/$t"
  cargo fuzz run "${flags[@]}" "$t" "tests/fuzz/corpus/$t" -- \
    "${extra[@]}" -max_total_time="$secs" -timeout=5 -rss_limit_mb=1024 -print_final_stats=1 \
    -artifact_prefix="tests/fuzz/artifacts/$t/" >"tests/fuzz/logs/$t.log" 2>&1
}
failed=()
for ((i = 0; i < ${#targets[@]}; i += 2)); do
  pids=()
  for t in "${targets[@]:i:2}"; do
    run_one "$t" &
    pids+=("$!:$t")
  done
  for p in "${pids[@]}"; do
    wait "${p%%:*}" || failed+=("${p#*:}")
  done
done
for t in "${targets[@]}"; do
  printf '%-12s %s\n' "$t" "$(grep -E '^#[0-9]+' "tests/fuzz/logs/$t.log" | tail -1)"
done
if [ ${#failed[@]} -gt 0 ]; then
  for t in "${failed[@]}"; do
    echo "== fuzz target $t FAILED (tests/fuzz/logs/$t.log):"
    grep -E 'panicked|ERROR|SUMMARY|Test unit written' "tests/fuzz/logs/$t.log" | head -20
  done
  exit 1
fi
echo "== fuzz ok: ${#targets[@]} targets, ${secs} s each"
