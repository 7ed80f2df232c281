file(GLOB SMASIM_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(smasim_io STATIC ${SMASIM_IO_SOURCES})
target_include_directories(smasim_io PUBLIC ${CMAKE_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(smasim_io PUBLIC ${HDF5_LIBRARIES} toml11::toml11 OpenSSL::Crypto)
# Private: matio's pkg-config flags (an HDF5 include directory) stay out of
# every other target's compile line; only io/mat_file.cpp includes matio.h.
target_link_libraries(smasim_io PRIVATE PkgConfig::MATIO)
