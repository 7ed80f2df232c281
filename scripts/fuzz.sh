#!/usr/bin/env bash
# Fuzzes smasim's input parsers with libFuzzer (issue 6), fit for CI: builds
# the targets in tests/fuzz/ with clang++ -fsanitize=fuzzer,address,undefined
# from just the sources the parsers need (not the CMake project), replays
# tests/fuzz/known_crashes/ through every target, then runs each target for
# FUZZ_SECONDS (default 60) seconds, at most nproc targets at a time, seeded
# with the shipped input files. Prints per target the inputs it executed and
# exits non-zero on any finding: a crash, a sanitizer report, an exception
# other than io::InputError, a broken contract (tests/fuzz/README.md), a hang
# (> 10 s on one input), a memory blow-up (> 2 GB), a leak, a target that
# overran its time; the reproducing input is left in $SMASIM_FUZZ_DIR/artifacts/.
#
# Total time: the build (measured 1-2 min from scratch on 2 shared cores;
# objects are reused) plus ceil(targets / nproc) * FUZZ_SECONDS, each target
# bounded by `timeout` at FUZZ_SECONDS + 60 s. FUZZ_SECONDS=60 on 2 cores,
# from scratch: 248 s in all.
#
#   scripts/fuzz.sh                  # build-fuzz/, 60 s per target
#   FUZZ_SECONDS=600 scripts/fuzz.sh # longer
#   FUZZ_JOBS=1 scripts/fuzz.sh      # one target at a time
#   scripts/fuzz.sh build-fuzz/artifacts/crash-…   # replay inputs through every target
#   scripts/fuzz.sh tests/fuzz/known_crashes/*     # must be rejected cleanly
#   FUZZ_STACK_KB=8192 scripts/fuzz.sh             # the targets' stack (default 256 KiB)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${SMASIM_FUZZ_DIR:-$root/build-fuzz}
seconds=${FUZZ_SECONDS:-60}
jobs=${FUZZ_JOBS:-$(nproc)}
shared_data=${SMASIM_SHARED_DATA_DIR:-$root/../shared/data}
# FUZZ_TARGETS picks targets by name; mat_file (the .mat reader) is not in
# the default set: libmatio 1.5.23 spends unbounded time and memory on some
# damaged compressed struct headers before smasim can check them
# (tests/fuzz/README.md), a finding in the library that CI cannot fix.
read -r -a targets <<< "${FUZZ_TARGETS:-scenario parameters measured_data}"
# The stack the targets run on, in KiB (`ulimit -s`). toml11 parses nested
# values by recursion: in this sanitizer build 8 MiB overflow only at some
# 1200 nested arrays (700 inline tables), which libFuzzer's mutations (runs
# of at most 128 repeated bytes) hardly ever build, and 8000 nested brackets
# crashed smasim (issue 10). At 256 KiB toml11 overflows at 69 arrays (44
# inline tables), so a missing or too generous bound on nesting
# (io/toml_prescan.h: 16 levels) is a finding.
stack_kb=${FUZZ_STACK_KB:-256}
script_start=$(date +%s)

"$root/scripts/setup.sh"
# clang 16 and its sanitizer/libFuzzer runtimes are only needed here, so
# they are installed here rather than by setup.sh for every build.
if ! dpkg-query -W -f='${Status}' clang-16 libclang-rt-16-dev 2>/dev/null | grep -q "install ok installed"; then
  if [ "$(id -u)" -ne 0 ]; then sudo=sudo; else sudo=; fi
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends clang-16 libclang-rt-16-dev \
    || { DEBIAN_FRONTEND=noninteractive $sudo apt-get update -q && \
         DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends clang-16 libclang-rt-16-dev; }
fi
cxx=${SMASIM_FUZZ_CXX:-}
if [ -z "$cxx" ]; then
  # clang 16 for its newer libFuzzer and sanitizers; clang 14 builds the
  # targets too (SMASIM_FUZZ_CXX=clang++-14 with libclang-rt-14-dev).
  for c in clang++-16 clang++; do
    if command -v "$c" > /dev/null; then cxx=$c; break; fi
  done
fi
[ -n "$cxx" ] || { echo "fuzz: no clang++ found (Debian packages clang-16, libclang-rt-16-dev)" >&2; exit 1; }

mkdir -p "$out/obj" "$out/artifacts" "$out/corpus"
common=(-std=c++20 -O2 -g -fno-omit-frame-pointer -fno-sanitize-recover=undefined
        -I"$root" -I/usr/include/hdf5/serial -isystem /usr/include/eigen3)
library=(simulation/scenario.cpp simulation/gains_file.cpp solver/integrator_catalog.cpp simulation/parameter_file.cpp io/toml_support.cpp io/toml_prescan.cpp io/utf8.cpp io/measured_data.cpp io/mat_file.cpp)
for f in "$root"/models/*.cpp; do library+=("models/$(basename "$f")"); done
# The HDF5 reader of measured data links against the serial HDF5 library.
libs=(-L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5 -lmatio)

# The parsers' sources, instrumented for coverage (fuzzer-no-link) and the
# sanitizers, compiled in parallel; an object is reused while it is newer
# than its source and every header of the project.
start=$(date +%s)
newest_header=$(find "$root/io" "$root/models" "$root/solver" "$root/simulation" "$root/validation" -name '*.h' \
                  -printf '%T@\n' | sort -n | tail -1)
pids=()
objects=()
for src in "${library[@]}"; do
  obj="$out/obj/$(echo "$src" | tr / _).o"
  objects+=("$obj")
  if [ -f "$obj" ] && [ "$obj" -nt "$root/$src" ] &&
     [ "$(stat -c %Y "$obj")" -gt "${newest_header%.*}" ]; then continue; fi
  "$cxx" "${common[@]}" -fsanitize=fuzzer-no-link,address,undefined -c "$root/$src" -o "$obj" &
  pids+=($!)
  # At most nproc compilers at a time.
  if [ ${#pids[@]} -ge "$(nproc)" ]; then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
done
for p in "${pids[@]}"; do wait "$p"; done
pids=()
for target in "${targets[@]}"; do
  "$cxx" "${common[@]}" -fsanitize=fuzzer,address,undefined \
    "$root/tests/fuzz/fuzz_$target.cpp" "${objects[@]}" "${libs[@]}" -o "$out/fuzz_$target" &
  pids+=($!)
  if [ ${#pids[@]} -ge "$(nproc)" ]; then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
done
for p in "${pids[@]}"; do wait "$p"; done
echo "fuzz: built ${targets[*]/#/fuzz_} with $cxx in $(( $(date +%s) - start )) s"

# Symbolised stack traces in sanitizer reports, when a symbolizer is there.
for s in llvm-symbolizer-16 /usr/lib/llvm-16/bin/llvm-symbolizer llvm-symbolizer-14 llvm-symbolizer; do
  if command -v "$s" > /dev/null; then export ASAN_SYMBOLIZER_PATH=$(command -v "$s"); break; fi
done

# Replay: the given inputs (or the known crashes) through every target.
replay() {
  local status=0
  for target in "${targets[@]}"; do
    if ( ulimit -s "$stack_kb" && exec "$out/fuzz_$target" "$@" ) > "$out/replay_$target.log" 2>&1; then
      echo "fuzz_$target: replayed $# inputs: ok"
    else
      echo "fuzz_$target: replayed $# inputs: FAILED (log: $out/replay_$target.log)" >&2
      grep -E 'ERROR|runtime error|threw|returned|SUMMARY' "$out/replay_$target.log" | head -10 >&2 || true
      status=1
    fi
  done
  return $status
}
if [ $# -gt 0 ]; then
  replay "$@"
  exit
fi
replay "$root"/tests/fuzz/known_crashes/*

# Seed corpora: copies, so that libFuzzer's new inputs never land in data/.
# Text data files are cut to their first 60 lines (the targets take at most
# 16 kB, -max_len); a description is also paired with its first data file,
# split by the line fuzz_measured_data.cpp looks for.
seeds="$out/seeds"
rm -rf "$seeds"
for target in "${targets[@]}"; do mkdir -p "$seeds/$target"; done
# The known crashes seed every target too: near them lie their variants.
for target in "${targets[@]}"; do cp "$root"/tests/fuzz/known_crashes/* "$seeds/$target/"; done
cp "$root"/data/scenarios/*.toml "$root"/data/scenarios/adversarial/*.toml "$seeds/scenario/"
cp "$root"/data/params/*.toml "$root"/data/scenarios/adversarial/edge_start_params.toml "$seeds/parameters/"
n=0
for data in "$root"/data/measured/*/*.txt "$shared_data"/flexinol-isobaric/*.txt; do
  [ -f "$data" ] || continue
  n=$((n + 1))
  head -n 60 "$data" > "$seeds/measured_data/text_$n.txt"
done
# The .mat reader: the smallest shared MATLAB files (Simulink logs, 16-28 kB).
if [ -d "$seeds/mat_file" ]; then
  for data in "$shared_data"/actuator-linear-pwm/SensorVoltage_*.mat; do
    if [ -f "$data" ]; then cp "$data" "$seeds/mat_file/"; fi
  done
fi
for description in "$root"/data/measured/*.toml "$root"/data/measured/*/dataset.toml; do
  [ -f "$description" ] || continue
  n=$((n + 1))
  first=$(sed -n 's/^file *= *"\(.*\)"/\1/p' "$description" | head -1)
  { cat "$description"; printf '#---- data\n'
    if [ -n "$first" ] && [ -f "$(dirname "$description")/$first" ]; then head -n 60 "$(dirname "$description")/$first"; fi
  } > "$seeds/measured_data/description_$n.txt"
done

# Every target for $seconds, at most $jobs at a time. A finding is a
# non-zero exit (libFuzzer stops at the first crash, leak, timeout or OOM),
# a target that overran its time, or a new file in artifacts/.
artifacts_before=$(find "$out/artifacts" -type f | wc -l)
running=0
for target in "${targets[@]}"; do
  if [ "$running" -ge "$jobs" ]; then
    wait -n || true
    running=$((running - 1))
  fi
  mkdir -p "$out/corpus/$target"
  ( set +e
    ulimit -s "$stack_kb"
    timeout -k 10 $((seconds + 60)) "$out/fuzz_$target" "$out/corpus/$target" "$seeds/$target" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 \
      -dict="$root/tests/fuzz/$target.dict" -artifact_prefix="$out/artifacts/$target-" \
      -print_final_stats=1 > "$out/fuzz_$target.log" 2>&1
    echo $? > "$out/fuzz_$target.status" ) &
  running=$((running + 1))
done
wait

status=0
for target in "${targets[@]}"; do
  log="$out/fuzz_$target.log"
  code=$(cat "$out/fuzz_$target.status" 2> /dev/null || echo "none")
  case "$code" in
    0) result=ok ;;
    124|137) result="FAILED (overran $((seconds + 60)) s)"; status=1 ;;
    *) result="FAILED (exit $code)"; status=1 ;;
  esac
  # libFuzzer's final stat line "stat::number_of_executed_units: N", else
  # its last "#N" status line.
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  [ -n "$runs" ] || runs=$(grep -oE '^#[0-9]+' "$log" | tail -1 | tr -d '#')
  per_second=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  parsed=$(grep -o 'parsed [0-9]* inputs.*' "$log" | tail -1 || true)
  corpus=$(find "$out/corpus/$target" -type f | wc -l)
  echo "fuzz_$target: $result: ${runs:-?} inputs executed in ${seconds} s (${per_second:-?}/s; ${parsed:-no tally}); corpus $corpus (log: $log)"
  if [ "$code" != 0 ]; then
    grep -E 'ERROR|runtime error|threw|returned|Test unit written|SUMMARY' "$log" | head -20 >&2 || true
    tail -30 "$log" >&2
  fi
done
artifacts_after=$(find "$out/artifacts" -type f | wc -l)
if [ "$artifacts_after" -gt "$artifacts_before" ]; then
  echo "fuzz: $((artifacts_after - artifacts_before)) new artifacts:" >&2
  find "$out/artifacts" -type f -newermt "@$script_start" | sed 's/^/fuzz: artifact: /' >&2
  status=1
fi
echo "fuzz: $([ $status = 0 ] && echo 'no findings' || echo 'FINDINGS'); total $(( $(date +%s) - script_start )) s (build, replay, ${#targets[@]} targets x ${seconds} s, $jobs at a time, stack ${stack_kb} KiB)"
exit $status
