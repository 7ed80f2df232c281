find_package(GTest REQUIRED)
include(GoogleTest)
# One executable per test file (one file per unit under test).
file(GLOB SMASIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${SMASIM_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE smasim_validation GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SMASIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    SMASIM_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
    SMASIM_BINARY="$<TARGET_FILE:smasim>")
  add_dependencies(${name} smasim)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endforeach()
# The .mat import tests write their own files with libmatio (tests/mat_writer.h).
foreach(name test_mat_file test_actuator_dataset)
  if(TARGET ${name})
    target_link_libraries(${name} PRIVATE PkgConfig::MATIO)
  endif()
endforeach()

# The MPI sweep test (test_sweep: SweepMpi.*) run `mpirun -n 2` when the MPI sweep is built.
if(SMASIM_MPI AND TARGET test_sweep)
  target_compile_definitions(test_sweep PRIVATE SMASIM_TEST_MPI=1 SMASIM_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
