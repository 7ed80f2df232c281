#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer build of smasim and its whole
# test suite (issue 6): configures a separate build directory (build-asan/,
# override with SMASIM_ASAN_DIR) as a Debug build with
#   -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
# (g++), builds everything and runs every CTest test under it. Any sanitizer
# report fails the test it happens in (ASan aborts, UBSan does not recover),
# and so the script. Extra arguments go to ctest (e.g. -R Scenario).
#
# A few whole-study tests are left out of the sanitizer run (they pass in
# the plain build of scripts/test.sh, and the code they run is run under the
# sanitizers by smaller tests): the standard-problem study (every integrator
# down to rtol 1e-12 on HIRES, ROBER, Van der Pol and the Robertson DAE;
# about 150 s plain, far over 10 min instrumented; StiffProblems.* others
# run every integrator on the problems), the two full Ceres fits (about 65 s
# each plain; OutputSafety.NonConvergedFitLeavesParamsOutUntouched and
# RegressionTest.* others run the fit, its thread pool and its output), the
# solver-study sweep (SolverStudy.* others run its code at smaller sizes),
# and the figure tests
# (PlotCommand.*: the time is matplotlib's, identical in both builds; the
# C++ side of `smasim plot` runs under the sanitizers in
# PlotCommand.ForeignHdf5AndNonHdf5FilesAreRefusedWithNothingWritten).
# SMASIM_ASAN_ALL=1 runs them too. Without the exclusions, CI on 2 cores
# would exceed its 30 min budget.
#
# The Python package is not built here (-DSMASIM_BUILD_PYTHON=OFF): an
# instrumented extension cannot be loaded into Debian's uninstrumented
# python3 without preloading the sanitizer runtimes; the C++ it calls runs
# under the sanitizers in the C++ tests.
#
# SMASIM_ASAN_EXTRA_FLAGS adds compiler flags; it defaults to -O1 (the level
# the AddressSanitizer documentation recommends): the Debug build type stays
# (assertions on, -g), but at -O0 the Eigen-heavy studies run so slowly that
# two solver-study tests exceed their 300 s CTest timeout and the job takes
# 22 min on 2 cores instead of 15. SMASIM_ASAN_EXTRA_FLAGS= (empty) gives the
# plain -O0 Debug build.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SMASIM_ASAN_DIR:-$root/build-asan}
extra=${SMASIM_ASAN_EXTRA_FLAGS--O1}

"$root/scripts/setup.sh"
# -DEIGEN_MALLOC_ALREADY_ALIGNED=1: under AddressSanitizer Eigen stops
# trusting glibc's 16-byte malloc alignment and frees through its own
# offset scheme, while Debian's static libceres.a (not instrumented) holds
# instances of the same Eigen templates that use plain malloc; the linker
# keeps one copy of each, so a vector allocated by one and freed by the
# other is reported as a heap-buffer-overflow that the plain build cannot
# have. AddressSanitizer's malloc returns 16-byte aligned blocks on
# x86-64, as glibc's does, so the override is what the plain build does.
sanitize="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
start=$(date +%s)
# -g1: line tables only, which is all a sanitizer report needs (file:line
# in every frame); full -g made the build and its links take 13 min.
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_C_FLAGS_DEBUG="-g1" -DCMAKE_CXX_FLAGS_DEBUG="-g1" \
  -DCMAKE_C_FLAGS="$sanitize $extra" -DCMAKE_CXX_FLAGS="$sanitize $extra" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DSMASIM_BUILD_PYTHON=OFF
cmake --build "$build" -j"$(nproc)"
built=$(date +%s)
echo "sanitize: build took $(( built - start )) s"

# Child processes (the tests run the smasim binary) inherit these.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:check_initialization_order=1:strict_init_order=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
cd "$build"
status=0
excluded=()
if [ "${SMASIM_ASAN_ALL:-0}" != 1 ]; then
  excluded=(-E '^(StiffProblems\.ProblemStudyChecksItselfAndWritesItsFile|RegressionTest\.FitRecoversTheSyntheticParametersAndStartingFromTheDataIsSooner|RegressionTest\.FlexinolJointFitConvergesFromTheDefaultParameterFile|SolverStudy\.ErrorFallsAlongEachSweep|PlotCommand\.(RunsSelectsByPatternAndPdfAndSvgAreWrittenAtomically|PaperCompareAndFitFilesRedrawTheirStudysFigures|StudyFileRedrawsTheStudysOwnFigures|AFigureNeverReplacesAnInput|MaterialPointFiguresPlotTheRunsData|ClosedLoopFiguresPlotTheSamplesAndTheLast20Seconds|FailedRunIsPlottedAsFarAsComputedAndSaysWhereItStopped|SeveralFilesGiveEveryRunFigureOverlaidOneLinePerRun))$')
  echo "sanitize: left out (see the header of this script): ${excluded[1]}"
fi
ctest --output-on-failure -j"$(nproc)" --timeout 1200 "${excluded[@]}" "$@" || status=$?
echo "sanitize: tests took $(( $(date +%s) - built )) s (build + tests $(( $(date +%s) - start )) s)"
exit $status
