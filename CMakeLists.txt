cmake_minimum_required(VERSION 3.25)
project(motex VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# The cost matrix is vectorized for the build machine by default; turn off for portable binaries.
option(MOTEX_NATIVE "Optimize for the build machine's CPU (-march=native)" ON)
option(MOTEX_BUILD_TESTS "Build the test suite" ON)
option(MOTEX_BUILD_BENCH "Build the benchmarks" ON)
# Sanitizers for every target: "address,undefined" (ASan+UBSan, also LeakSanitizer) or "thread".
set(MOTEX_SANITIZE "" CACHE STRING "Sanitizers to build with (-fsanitize=...), e.g. address,undefined or thread")
# libFuzzer targets in fuzz/ (clang only); all code gets coverage instrumentation (fuzzer-no-link).
option(MOTEX_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)

if(MOTEX_SANITIZE)
  # Frame pointers and line tables for readable traces (file:line is all a report needs; full -g
  # made the sanitizer builds ~1.5x slower to compile); any UB report is an error (no recovery).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    set(MOTEX_SANITIZE_DEBUG -gline-tables-only)
  else()
    set(MOTEX_SANITIZE_DEBUG -g1)
  endif()
  add_compile_options(-fsanitize=${MOTEX_SANITIZE} -fno-omit-frame-pointer ${MOTEX_SANITIZE_DEBUG})
  add_link_options(-fsanitize=${MOTEX_SANITIZE})
  if(MOTEX_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()
if(MOTEX_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MOTEX_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  if(NOT MOTEX_SANITIZE)
    # The coverage hooks of fuzzer-no-link code are defined by the sanitizer runtime.
    message(FATAL_ERROR "MOTEX_FUZZ needs MOTEX_SANITIZE (e.g. address,undefined)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# ccache does not cache a compile that uses a precompiled header unless told the PCH's defines
# and time macros are safe to ignore (the tests use none through ccache now: tests/CMakeLists.txt;
# this keeps any later PCH cacheable).
if(CMAKE_CXX_COMPILER_LAUNCHER MATCHES "ccache$")
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
      "CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime"
      ${CMAKE_CXX_COMPILER_LAUNCHER})
endif()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(draco REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(glm REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(CLI11 REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

add_compile_options(-Wall -Wextra)
# CI builds its clang configurations (CMakePresets.json: debug-asan, tsan) with warnings as errors.
option(MOTEX_WERROR "Treat compiler warnings as errors" OFF)
if(MOTEX_WERROR)
  add_compile_options(-Werror)
endif()

include(GNUInstallDirs)
add_subdirectory(core)
add_subdirectory(lib)
add_subdirectory(proto)
add_subdirectory(cli)
add_subdirectory(server)
include(cmake/motex_install.cmake)
if(MOTEX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MOTEX_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MOTEX_FUZZ)
  enable_testing()
  add_subdirectory(fuzz)
endif()
