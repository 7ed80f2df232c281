#!/usr/bin/env bash
# Sets up, builds and runs every test (GoogleTest, and the Python package's
# pytest suite, python/tests/, through CTest).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh"
cd "${SMASIM_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j"$(nproc)" --timeout 600
