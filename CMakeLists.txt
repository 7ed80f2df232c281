cmake_minimum_required(VERSION 3.25)
project(smasim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(SMASIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SMASIM_BUILD_PYTHON "Build the Python package (python/) when Python 3 and pybind11 are found" ON)
# The benchmarks (bench/) need Google Benchmark; scripts/bench.sh turns
# them on. Off by default: CI (scripts/build.sh) does not time anything.
option(SMASIM_BUILD_BENCH "Build the benchmarks in bench/ (needs Google Benchmark)" OFF)

find_package(SUNDIALS 6.4 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(toml11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Ceres REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of inputs (io/input_record.h)
# MATLAB .mat import (io/mat_file.h). Debian's libmatio is built with HDF5,
# so it reads v7.3 files as well as v5; it ships a pkg-config file only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio>=1.5.17)
# Optional: `mpirun -n N smasim sweep` (simulation/mpi/). Without it the
# sweep runs on threads and refuses, with a message saying so, to run under
# an MPI launcher. -DSMASIM_WITH_MPI=OFF builds without MPI where it is
# installed (what a machine without it gets).
option(SMASIM_WITH_MPI "Build the MPI sweep (mpirun -n N smasim sweep) when MPI is found" ON)
set(SMASIM_MPI OFF)
if(SMASIM_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(SMASIM_MPI ON)
    message(STATUS "MPI found (${MPI_CXX_LIBRARY_VERSION_STRING}): smasim sweep runs under mpirun too")
  else()
    message(STATUS "MPI not found: smasim sweep runs on threads only (install libopenmpi-dev for mpirun)")
  endif()
else()
  message(STATUS "SMASIM_WITH_MPI=OFF: smasim sweep runs on threads only")
endif()

# The git revision is baked into the binary for `smasim --version` and the
# HDF5 file attributes.
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  OUTPUT_VARIABLE SMASIM_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_QUIET)
if(NOT SMASIM_GIT_REVISION)
  set(SMASIM_GIT_REVISION "unknown")
endif()

# -Wextra's missing-field-initializers fires on every designated initializer
# that leaves a defaulted member out, which is how options are written here
# (STYLE.md §9).
# The static libraries are also linked into the Python module (python/),
# which is a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wno-missing-field-initializers)

# Dependency rule (ARCHITECTURE.md): models <- solver is forbidden; each
# folder is one library and links only what the rule allows.
add_subdirectory(models)
add_subdirectory(solver)
add_subdirectory(controllers)
add_subdirectory(io)
add_subdirectory(simulation)
add_subdirectory(validation)
add_subdirectory(app)

if(SMASIM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(SMASIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# After enable_testing(), so that its pytest suite is registered in ctest.
if(SMASIM_BUILD_PYTHON)
  add_subdirectory(python)
endif()
