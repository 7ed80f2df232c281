# Studies built from the parts (ARCHITECTURE.md): hysteresis loops, the
# paper's step responses and Table 1, solver work-precision, tuning,
# regression against measured data, plots.
file(GLOB SMASIM_VALIDATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(smasim_validation STATIC ${SMASIM_VALIDATION_SOURCES})
target_include_directories(smasim_validation PUBLIC ${CMAKE_SOURCE_DIR})
find_package(Threads REQUIRED)  # parallel_runs.h
target_link_libraries(smasim_validation PUBLIC smasim_simulation Ceres::ceres Threads::Threads)
