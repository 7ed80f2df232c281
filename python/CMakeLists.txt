# The `smasim` Python package (ARCHITECTURE.md: python/ may use simulation
# and validation): the compiled core _smasim (pybind11, Debian's
# pybind11-dev) plus the pure-Python layer in smasim/. Built into
# build/python/smasim/, so `PYTHONPATH=build/python /usr/bin/python3 -c
# "import smasim"` works without installing; `cmake --install` puts the
# package into Debian's Python path (SMASIM_PYTHON_INSTALL_DIR).
#
# Debian's /usr/bin/python3 is the interpreter: it has numpy, h5py and
# matplotlib from apt; another python3 first on PATH (pyenv) would not.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for the smasim package")
endif()
find_package(Python3 COMPONENTS Interpreter Development)
set(PYBIND11_FINDPYTHON ON)
if(Python3_FOUND)
  find_package(pybind11 CONFIG)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "smasim Python package: not built (needs python3-dev and pybind11-dev: scripts/setup.sh)")
  set(SMASIM_PYTHON_MODULE OFF PARENT_SCOPE)
  return()
endif()
set(SMASIM_PYTHON_MODULE ON PARENT_SCOPE)
message(STATUS "smasim Python package: ${Python3_EXECUTABLE}, pybind11 ${pybind11_VERSION}")

set(SMASIM_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/smasim)
# NO_EXTRAS: no link-time optimisation (it only lengthens the link of the
# static libraries) and no stripping.
pybind11_add_module(_smasim MODULE NO_EXTRAS module.cpp studies.cpp python_controller.cpp)
target_link_libraries(_smasim PRIVATE smasim_validation)
target_include_directories(_smasim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(_smasim PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SMASIM_PYTHON_PACKAGE_DIR})

# The pure-Python files go beside the module (copied at build time, so an
# edit needs only a rebuild).
file(GLOB SMASIM_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/smasim/*.py)
set(SMASIM_PYTHON_COPIES)
foreach(src ${SMASIM_PYTHON_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${SMASIM_PYTHON_PACKAGE_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy ${src} ${SMASIM_PYTHON_PACKAGE_DIR}/${name}
    DEPENDS ${src} VERBATIM)
  list(APPEND SMASIM_PYTHON_COPIES ${SMASIM_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(smasim_python ALL DEPENDS ${SMASIM_PYTHON_COPIES} _smasim)

execute_process(COMMAND ${Python3_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
  OUTPUT_VARIABLE SMASIM_DEFAULT_PYTHON_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
set(SMASIM_PYTHON_INSTALL_DIR ${SMASIM_DEFAULT_PYTHON_DIR} CACHE PATH
    "where `cmake --install` puts the smasim package")
install(TARGETS _smasim LIBRARY DESTINATION ${SMASIM_PYTHON_INSTALL_DIR}/smasim)
install(FILES ${SMASIM_PYTHON_SOURCES} DESTINATION ${SMASIM_PYTHON_INSTALL_DIR}/smasim)

# The pytest suite (python/tests/), run by ctest like the C++ tests, on the
# package in the build tree.
if(SMASIM_BUILD_TESTS)
  add_test(NAME python_pytest
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_pytest PROPERTIES TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SMASIM_BINARY=$<TARGET_FILE:smasim>;SMASIM_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endif()
