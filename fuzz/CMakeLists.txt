# libFuzzer targets (MOTEX_FUZZ=ON, clang): one per fuzz_<target>.cpp. Every library is built
# with -fsanitize=fuzzer-no-link (top-level CMakeLists.txt); use with MOTEX_SANITIZE=address,undefined.
#
# ctest runs, per target (label "fuzz"):
#   fuzz_regress:<target>  every input in fuzz/regressions/<target>/ once (past findings)
#   fuzz:<target>          MOTEX_FUZZ_SECONDS of fuzzing from the seeds in fuzz/corpus/<target>/
#                          (new inputs go to build/fuzz-corpus/<target>/, crashes to
#                          build/fuzz-artifacts/<target>/)
set(MOTEX_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")

file(GLOB MOTEX_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
# The Range parser arrives with server/byte_ranges.{h,cpp} (branch httpharden).
if(NOT EXISTS ${PROJECT_SOURCE_DIR}/server/byte_ranges.h)
  list(FILTER MOTEX_FUZZ_SOURCES EXCLUDE REGEX "/fuzz_ranges\\.cpp$")
endif()
# Targets CI replays but does not fuzz (none now: mtex_open, once excluded for Draco encoder
# crashes on hostile textures, ran 600 s clean on 2026-12-16). Long runs: fuzz/campaign.sh.
set(MOTEX_FUZZ_CI_EXCLUDE "" CACHE STRING "fuzz targets ctest does not fuzz (regressions still replay)")
foreach(src ${MOTEX_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" target ${name})
  add_executable(${name} ${src})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE motex_core motex_proto motexd_lib draco::draco PkgConfig::HTTPLIB)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})

  set(corpus ${PROJECT_BINARY_DIR}/fuzz-corpus/${target})
  set(artifacts ${PROJECT_BINARY_DIR}/fuzz-artifacts/${target}/)
  file(MAKE_DIRECTORY ${corpus} ${artifacts})
  # -rss_limit_mb / -malloc_limit_mb: an input that allocates more than this is a finding
  # (bounded memory is a requirement); -timeout: one input may take at most 10 s.
  # Targets with open findings (fuzz/README or the closing note) keep only their regression
  # replays in CI, so a random run cannot turn main red on a known bug.
  if(NOT target IN_LIST MOTEX_FUZZ_CI_EXCLUDE)
  add_test(NAME fuzz:${target}
    COMMAND ${name} -max_total_time=${MOTEX_FUZZ_SECONDS} -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10
      -print_final_stats=1 -artifact_prefix=${artifacts} ${corpus} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  set_tests_properties(fuzz:${target} PROPERTIES LABELS fuzz TIMEOUT 300)
  else()
    message(STATUS "fuzz: ${target} is not fuzzed by ctest (MOTEX_FUZZ_CI_EXCLUDE); its regressions are replayed")
  endif()

  file(GLOB regressions CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target}/*)
  if(regressions)
    add_test(NAME fuzz_regress:${target} COMMAND ${name} -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=30 ${regressions})
    set_tests_properties(fuzz_regress:${target} PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
endforeach()
# The stream target runs the CLI's stream parser.
target_sources(fuzz_stream PRIVATE ${PROJECT_SOURCE_DIR}/cli/stream_client.cpp ${PROJECT_SOURCE_DIR}/cli/stream_url.cpp
  ${PROJECT_SOURCE_DIR}/cli/stream_resume.cpp)

# Writes the seed corpora (small inputs made with the project's own writers) into fuzz/corpus/.
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE motex_core motex_proto motexd_lib draco::draco)
target_include_directories(fuzz_make_seeds PRIVATE ${PROJECT_SOURCE_DIR})
