#!/usr/bin/env bash
# Installs what is missing (scripts/setup.sh), configures and builds smasim
# into build/ (override with SMASIM_BUILD_DIR). Extra arguments go to cmake's
# configure step.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SMASIM_BUILD_DIR:-$root/build}
"$root/scripts/setup.sh"
# Release at -O2: RelWithDebInfo's code without its debug information, so
# that the 55 test executables compile and link faster (CI's 30-minute
# budget); -DCMAKE_BUILD_TYPE=RelWithDebInfo as an extra argument gives a
# debuggable build of the same code.
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" -DCMAKE_C_FLAGS_RELEASE="-O2 -DNDEBUG" "$@"
cmake --build "$build" -j"$(nproc)"
