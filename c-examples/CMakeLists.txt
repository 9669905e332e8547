# The C and C++ examples with CMake, against an installed librsa:
#
#   make install PREFIX=/opt/rsa                      (at the repository root)
#   cmake -S c-examples -B build -DCMAKE_PREFIX_PATH=/opt/rsa && cmake --build build
#
# Without an installed librsa, the header and the library cargo built in
# this checkout are used (cargo build --release first; -DRSA_BUILD_DIR=...
# for another build). embree_trace and rsa_vs_embree are built only when
# Embree 3 is found.
cmake_minimum_required(VERSION 3.13)
project(rsa_examples LANGUAGES C CXX)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
option(RSA_EXAMPLES_WERROR "Build the examples with -Werror" ON)
add_compile_options(-Wall -Wextra -pedantic)
if(RSA_EXAMPLES_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Threads REQUIRED)
find_package(rsa 0.1 CONFIG QUIET)
if(rsa_FOUND)
  message(STATUS "librsa ${rsa_VERSION}: ${rsa_INCLUDE_DIRS}")
else()
  set(RSA_BUILD_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../target/release" CACHE PATH "where cargo built librsa.so")
  find_library(RSA_LIBRARY rsa PATHS "${RSA_BUILD_DIR}" NO_DEFAULT_PATH)
  if(NOT RSA_LIBRARY)
    message(FATAL_ERROR "librsa not found: install it (make install PREFIX=DIR) and pass -DCMAKE_PREFIX_PATH=DIR, "
                        "or run cargo build --release in the checkout")
  endif()
  message(STATUS "librsa of the checkout: ${RSA_LIBRARY}")
  # Programs record the soname librsa.so.0; cargo writes only librsa.so.
  file(CREATE_LINK "${RSA_LIBRARY}" "${CMAKE_BINARY_DIR}/librsa.so.0" SYMBOLIC)
  add_library(rsa::rsa SHARED IMPORTED)
  set_target_properties(rsa::rsa PROPERTIES
    IMPORTED_LOCATION "${RSA_LIBRARY}"
    IMPORTED_SONAME "librsa.so.0"
    INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/../include")
  set(CMAKE_BUILD_RPATH "${CMAKE_BINARY_DIR}")
endif()

# The SPD tracers' own parser, camera, shading and threads; no fused
# multiply-add, so that their rays are the Rust procedure's bit for bit.
add_library(spd STATIC spd/nff.c spd/prims.c spd/whitted.c spd/render.c spd/ppm.c spd/cli.c)
target_compile_options(spd PUBLIC -ffp-contract=off)
target_link_libraries(spd PUBLIC Threads::Threads m)

add_executable(spdtrace spdtrace.c)
target_link_libraries(spdtrace PRIVATE spd rsa::rsa)

foreach(example minimal probe_grid user_geometry)
  add_executable(${example} ${example}.c)
  target_link_libraries(${example} PRIVATE rsa::rsa m)
endforeach()

add_executable(cpp_example cpp_example.cpp)
target_link_libraries(cpp_example PRIVATE rsa::rsa Threads::Threads)

if(TARGET rsa::rsa_static)
  # the same minimal program with librsa linked in
  add_executable(minimal_static minimal.c)
  target_link_libraries(minimal_static PRIVATE rsa::rsa_static m)
endif()

find_path(EMBREE3_INCLUDE_DIR embree3/rtcore.h)
find_library(EMBREE3_LIBRARY embree3)
if(EMBREE3_INCLUDE_DIR AND EMBREE3_LIBRARY)
  add_executable(embree_trace embree_trace.c)
  target_include_directories(embree_trace PRIVATE "${EMBREE3_INCLUDE_DIR}")
  target_link_libraries(embree_trace PRIVATE spd "${EMBREE3_LIBRARY}")
  add_executable(rsa_vs_embree rsa_vs_embree.c)
  target_include_directories(rsa_vs_embree PRIVATE "${EMBREE3_INCLUDE_DIR}")
  target_link_libraries(rsa_vs_embree PRIVATE rsa::rsa "${EMBREE3_LIBRARY}" m)
else()
  message(STATUS "embree_trace and rsa_vs_embree skipped: Embree 3 not found (Debian: apt-get install libembree-dev)")
endif()
