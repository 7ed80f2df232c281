# The wiring of one run: scenario schema -> system (model + load + input or
# closed loop) -> integrator -> driver -> record (ARCHITECTURE.md).
#
# The shipped scenario and gain files are compiled into the binary, so that
# `smasim hysteresis` and `smasim paper` reproduce the paper from a binary
# alone; data/ stays the one place they are edited.
file(GLOB SMASIM_SCENARIO_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/data/scenarios/*.toml
     ${CMAKE_SOURCE_DIR}/data/gains/*.toml ${CMAKE_SOURCE_DIR}/data/paper/*.toml)
set(SMASIM_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/embedded_data_texts.cpp)
add_custom_command(
  OUTPUT ${SMASIM_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${SMASIM_EMBEDDED} -DDATA_DIR=${CMAKE_SOURCE_DIR}/data
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_data.cmake
  VERBATIM
  DEPENDS ${SMASIM_SCENARIO_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_data.cmake
  COMMENT "Embedding data/scenarios/*.toml, data/gains/*.toml and data/paper/*.toml")

file(GLOB SMASIM_SIMULATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(smasim_simulation STATIC ${SMASIM_SIMULATION_SOURCES} ${SMASIM_EMBEDDED})
target_include_directories(smasim_simulation PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(smasim_simulation PUBLIC
  smasim_models smasim_solver smasim_controllers smasim_io toml11::toml11)
target_compile_definitions(smasim_simulation PUBLIC
  SMASIM_VERSION="${PROJECT_VERSION}"
  SMASIM_GIT_REVISION="${SMASIM_GIT_REVISION}"
  SMASIM_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  SMASIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The MPI sweep (simulation/mpi/) is a library of its own, linked only into
# the command line: nothing else depends on MPI.
if(SMASIM_MPI)
  add_library(smasim_sweep_mpi STATIC ${CMAKE_CURRENT_SOURCE_DIR}/mpi/sweep_mpi.cpp)
  target_link_libraries(smasim_sweep_mpi PUBLIC smasim_simulation MPI::MPI_CXX)
  target_compile_definitions(smasim_sweep_mpi PUBLIC SMASIM_HAVE_MPI=1)
endif()
