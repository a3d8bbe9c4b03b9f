find_package(Catch2 REQUIRED)
include(Catch)

# MOTEX_WERROR covers the shipped code (core, proto, server, cli, fuzz); the tests are not yet
# held to it (Catch2 macros under clang have not been swept).
if(MOTEX_WERROR)
  add_compile_options(-Wno-error)
endif()

# Tests find the source tree (scripts, tests/node's third-party checkers) through this.
# One variable only: catch_discover_tests splits a list given to ENVIRONMENT.
set(MOTEX_TEST_ENV "MOTEX_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# Shared helpers: Catch2's main, temp dirs, shared data, the motexd harness.
add_library(motex_test_main STATIC test_main.cpp test_support.cpp)
target_link_libraries(motex_test_main PUBLIC Catch2::Catch2 motex_core motex_proto PkgConfig::HTTPLIB)
# The checkout's paths live in one generated source (test::source_dir() and friends), not in
# every test's -D flags: a compile command without absolute paths is the same in any clone, so
# ccache (base_dir) serves a fresh CI checkout what another clone compiled.
# Not __FILE__: ccache's base_dir makes it relative to the build directory.
configure_file(test_paths.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/test_paths.cpp @ONLY)
target_sources(motex_test_main PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/test_paths.cpp)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/test_paths.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
# A precompiled Catch2 header, only for clang without ccache. Measured on test_proto.cpp: gcc -O3
# 15.0 s with it, 13.3 s without; clang ASan 18.4 s with, 21.3 s without. Through ccache it
# defeats the cache: the PCH's absolute path (inside -Xclang for clang, in gcc's .gch) differs in
# every checkout, so a fresh CI clone recompiled every test.
# (test_main.cpp defines CATCH_CONFIG_MAIN before including it, so it cannot use the PCH.)
set(MOTEX_TEST_PCH OFF)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND NOT CMAKE_CXX_COMPILER_LAUNCHER MATCHES "ccache")
  set(MOTEX_TEST_PCH ON)
endif()
if(MOTEX_TEST_PCH)
  target_precompile_headers(motex_test_main PUBLIC <catch2/catch.hpp>)
  set_source_files_properties(test_main.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endif()

# One Catch2 binary per component: tests/test_<component>.cpp.
file(GLOB MOTEX_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
list(FILTER MOTEX_TEST_SOURCES EXCLUDE REGEX "/test_(main|support)\\.cpp$")
foreach(src ${MOTEX_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE motex_test_main draco::draco)
  if(MOTEX_TEST_PCH)
    target_precompile_headers(${name} REUSE_FROM motex_test_main)
  endif()
  if(TARGET motexd_lib)
    target_link_libraries(${name} PRIVATE motexd_lib)
  endif()
  # The CLI is an executable, not a library: its URL parsing is compiled into its test.
  if(name STREQUAL "test_stream_url")
    target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/cli/stream_url.cpp)
  endif()
  # End-to-end tests run the built binaries.
  add_dependencies(${name} motex)
  if(TARGET motexd)
    add_dependencies(${name} motexd)
  endif()
  # Exit 77 = skipped (test::skip in test_support.h), never counted as passed. `-w NoTests`: a
  # ctest entry whose name matches no test case fails instead of passing with nothing run (a `;`
  # in a test name made ctest split it into two such entries).
  # The pacer tests check lateness with thousands of streams: beside another stream test on 2
  # cores they measure the neighbour (84 % within 33 ms instead of 90 %), so they run alone.
  set(serial FALSE)
  if(name STREQUAL "test_server_pacer")
    set(serial TRUE)
  endif()
  catch_discover_tests(${name} TEST_PREFIX "${name}:" EXTRA_ARGS -w NoTests PROPERTIES TIMEOUT 600
    SKIP_RETURN_CODE 77 RUN_SERIAL ${serial} ENVIRONMENT "${MOTEX_TEST_ENV}")
endforeach()

# The public API test links libmotex.so as a consumer does (its engine symbols are hidden, so
# the engine the test support links is a separate copy).
target_link_libraries(test_libmotex PRIVATE libmotex)

# The runtime library plays a texture without the builder (core/CMakeLists.txt: layers).
add_executable(runtime_link_check runtime_link_check.cpp)
target_link_libraries(runtime_link_check PRIVATE motex_runtime)
add_test(NAME runtime_link_check COMMAND bash -c
  "set -e; d=$(mktemp -d); trap 'rm -rf $d' EXIT; \"$0\" demo flag -o $d/flag >/dev/null; \"$0\" build $d/flag -o $d/flag.mtex >/dev/null; \"$1\" $d/flag.mtex 3000"
  $<TARGET_FILE:motex> $<TARGET_FILE:runtime_link_check>)

# Browser tests: the stream parser under node, and the viewer in Debian's headless Chromium
# against a real motexd.
find_program(NODE_EXE node)
if(NODE_EXE)
  add_test(NAME viewer_stream_parser COMMAND ${NODE_EXE} --test ${CMAKE_CURRENT_SOURCE_DIR}/browser/stream.test.mjs)
  set_tests_properties(viewer_stream_parser PROPERTIES SKIP_RETURN_CODE 77)
  if(TARGET motexd)
    add_test(NAME browser_viewer COMMAND ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/viewer.test.mjs $<TARGET_FILE:motexd>)
    set_tests_properties(browser_viewer PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
      ENVIRONMENT "MOTEX_ARTIFACTS=${PROJECT_BINARY_DIR}/test-artifacts")
    # The viewer playing encoding=weights (GPU morph targets, CPU fallback) against pc2.
    add_test(NAME browser_viewer_weights COMMAND ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/viewer_weights.test.mjs $<TARGET_FILE:motexd>)
    set_tests_properties(browser_viewer_weights PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
      ENVIRONMENT "MOTEX_ARTIFACTS=${PROJECT_BINARY_DIR}/test-artifacts")
    # The viewer's field on the GPU: 256 instances over one multiplexed stream, one draw call,
    # heatmap clicks steering the selected (session) instance.
    add_test(NAME browser_viewer_gpu_field COMMAND ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/viewer_gpu_field.test.mjs $<TARGET_FILE:motexd>)
    set_tests_properties(browser_viewer_gpu_field PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
      ENVIRONMENT "MOTEX_ARTIFACTS=${PROJECT_BINARY_DIR}/test-artifacts")
    # The motex-client package (clients/js) under node against real motexd processes; skipped
    # (77) when its npm packages are not installed (scripts/install-deps.sh: npm ci there).
    set(MOTEX_CLIENT_JS ${PROJECT_SOURCE_DIR}/clients/js)
    file(GLOB MOTEX_CLIENT_JS_TESTS CONFIGURE_DEPENDS ${MOTEX_CLIENT_JS}/test/*.test.mjs)
    add_test(NAME client_js COMMAND bash -c
      "test -d \"$0/node_modules/draco3d\" || { echo \"SKIPPED: missing $0/node_modules/draco3d\"; exit 77; }; exec \"$1\" --test --test-concurrency=1 \"\${@:2}\""
      ${MOTEX_CLIENT_JS} ${NODE_EXE} ${MOTEX_CLIENT_JS_TESTS})
    set_tests_properties(client_js PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77
      ENVIRONMENT "MOTEXD=$<TARGET_FILE:motexd>")
    # The package in headless Chromium from a page on a second origin (motexd --cors-origins).
    add_test(NAME browser_client_cors COMMAND bash -c
      "for p in \"$0/node_modules/playwright-core\" \"\${CHROMIUM:-/usr/bin/chromium}\"; do test -e \"$p\" || { echo \"SKIPPED: missing $p\"; exit 77; }; done; exec \"$1\" --test \"$2\""
      ${MOTEX_CLIENT_JS} ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/client_cors.test.mjs)
    set_tests_properties(browser_client_cors PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
      ENVIRONMENT "MOTEXD=$<TARGET_FILE:motexd>;MOTEX_ARTIFACTS=${PROJECT_BINARY_DIR}/test-artifacts")
    # MotexGpuField: 256 / 1,024 instances over one multiplexed weights stream in one instanced
    # draw call, drawn positions read back from the GPU = pc2; writes the README screenshot.
    add_test(NAME browser_gpu_field COMMAND bash -c
      "for p in \"$0/node_modules/playwright-core\" \"\${CHROMIUM:-/usr/bin/chromium}\"; do test -e \"$p\" || { echo \"SKIPPED: missing $p\"; exit 77; }; done; exec \"$1\" --test \"$2\""
      ${MOTEX_CLIENT_JS} ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/gpu_field.test.mjs)
    set_tests_properties(browser_gpu_field PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
      ENVIRONMENT "MOTEXD=$<TARGET_FILE:motexd>;MOTEX_ARTIFACTS=${PROJECT_BINARY_DIR}/test-artifacts")
    # frames?format=glb in three.js GLTFLoader + AnimationMixer in headless Chromium, each key
    # against format=pc2 (tests/browser/glb_three.test.mjs).
    add_test(NAME browser_glb_three COMMAND bash -c
      "for p in \"$0/node_modules/playwright-core\" \"$0/node_modules/three\" \"\${CHROMIUM:-/usr/bin/chromium}\"; do test -e \"$p\" || { echo \"SKIPPED: missing $p\"; exit 77; }; done; exec \"$1\" --test \"$2\""
      ${MOTEX_CLIENT_JS} ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/glb_three.test.mjs)
    set_tests_properties(browser_glb_three PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
      ENVIRONMENT "MOTEXD=$<TARGET_FILE:motexd>;MOTEX_ARTIFACTS=${PROJECT_BINARY_DIR}/test-artifacts")
  endif()
endif()

# The installed package (cmake/motex_install.cmake) and examples/play_to_pc2 built against it.
# Release builds only: in a sanitizer build the installed library is instrumented and a plain
# consumer cannot link it; that is not a skip but a test this build does not have.
if(NOT MOTEX_SANITIZE AND TARGET motexd)
  add_test(NAME install_package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_package.sh
    ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_CXX_COMPILER} ${CMAKE_INSTALL_LIBDIR})
  set_tests_properties(install_package PROPERTIES TIMEOUT 600 LABELS install)
endif()

# docker/k8s rendered and checked offline against the Kubernetes schemas and the pod security
# rules (tests/node/k8s_check.mjs, npm kubernetes-models + typescript), and docker/compose.yaml
# parsed by Debian's compose v1 (no Docker engine needed for `config`).
if(NODE_EXE)
  add_test(NAME k8s_manifests COMMAND bash -c
    "test -d \"$0/node_modules/kubernetes-models\" || { echo \"SKIPPED: missing $0/node_modules/kubernetes-models\"; exit 77; }; exec \"$1\" \"$0/k8s_check.mjs\" \"$2\""
    ${CMAKE_CURRENT_SOURCE_DIR}/node ${NODE_EXE} ${PROJECT_SOURCE_DIR})
  set_tests_properties(k8s_manifests PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
add_test(NAME compose_config COMMAND bash -c
  "command -v docker-compose >/dev/null || { echo 'SKIPPED: missing /usr/bin/docker-compose'; exit 77; }; cd \"$0\" && docker-compose -f docker/compose.yaml config -q && echo 'compose v1: docker/compose.yaml ok'"
  ${PROJECT_SOURCE_DIR})
set_tests_properties(compose_config PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
# docker/Dockerfile's runtime stage installs exactly the libraries the binaries link. Not in
# the sanitizer builds: the image is gcc's Release build, whose linker (Debian's --as-needed)
# drops libtinygltf and libstb, compiled in; clang's link keeps them as needed entries.
if(NOT MOTEX_SANITIZE AND TARGET motexd)
  add_test(NAME dockerfile_runtime_libs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dockerfile_runtime_libs.sh
    ${PROJECT_SOURCE_DIR} $<TARGET_FILE:motexd> $<TARGET_FILE:motex>)
endif()

# README "Blender" in headless Blender; skipped (exit 77) where Blender is not installed.
add_test(NAME blender_mesh_cache COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender_mesh_cache.sh
  $<TARGET_FILE:motex> ${PROJECT_SOURCE_DIR})
set_tests_properties(blender_mesh_cache PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS blender)
# The same on the original morph-sphere glTF (issue 16's x100 node); skipped without the shared data.
add_test(NAME blender_mesh_cache_morph_sphere COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender_mesh_cache.sh
  $<TARGET_FILE:motex> ${PROJECT_SOURCE_DIR} morph-sphere ${PROJECT_SOURCE_DIR}/../shared/data)
set_tests_properties(blender_mesh_cache_morph_sphere PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS blender)
