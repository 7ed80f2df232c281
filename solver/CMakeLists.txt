file(GLOB SMASIM_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(smasim_solver STATIC ${SMASIM_SOLVER_SOURCES})
target_include_directories(smasim_solver PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(smasim_solver PUBLIC
  SUNDIALS::ida_shared SUNDIALS::cvode_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixdense_shared
  Eigen3::Eigen Boost::headers)
# Boost 1.74's ublas (which Odeint's rosenbrock4 requires) calls
# std::allocator::construct, removed in C++20: see solver/rosenbrock4_stepper.h.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/rosenbrock4_stepper.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
