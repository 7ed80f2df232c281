#!/usr/bin/env bash
# Builds smasim in Release with the benchmarks (bench/, Google Benchmark),
# runs them and writes bench-results/<UTC time>-<git revision>.json; with a
# previous JSON as argument, prints the comparison against it
# (scripts/bench_compare.py). Not part of .ci/run: timings on a shared
# machine are noisy; the tests check results, the benchmarks check speed.
#
#   scripts/bench.sh [--repetitions N] [--filter REGEX] [PREVIOUS.json]
#
# Build directory: build-bench/ (override with SMASIM_BENCH_BUILD_DIR).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SMASIM_BENCH_BUILD_DIR:-$root/build-bench}
repetitions=5
filter=.
previous=
while [ $# -gt 0 ]; do
  case "$1" in
    --repetitions) repetitions=$2; shift 2 ;;
    --filter) filter=$2; shift 2 ;;
    -h|--help) sed -n 2,10p "$0"; exit 0 ;;
    *) previous=$1; shift ;;
  esac
done
if [ -n "$previous" ] && [ ! -f "$previous" ]; then
  echo "bench.sh: previous results $previous: no such file" >&2
  exit 2
fi
"$root/scripts/setup.sh"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" -DCMAKE_C_FLAGS_RELEASE="-O2 -DNDEBUG" \
  -DSMASIM_BUILD_TESTS=OFF -DSMASIM_BUILD_BENCH=ON >/dev/null
cmake --build "$build" -j"$(nproc)" --target bench_smasim closed_loop_work
results=$root/bench-results
mkdir -p "$results"
revision=$(git -C "$root" rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
out=$results/$(date -u +%Y%m%dT%H%M%SZ)-$revision.json
echo "bench.sh: machine load: $(uptime)"
"$build/bench/bench_smasim" --benchmark_filter="$filter" \
  --benchmark_repetitions="$repetitions" --benchmark_report_aggregates_only=true \
  --benchmark_out="$out" --benchmark_out_format=json \
  --benchmark_context=load="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "bench.sh: wrote $out"
if [ -n "$previous" ]; then
  /usr/bin/python3 "$root/scripts/bench_compare.py" "$previous" "$out"
fi
