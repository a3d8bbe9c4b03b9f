file(GLOB MOTEX_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${MOTEX_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE motex_core motex_proto PkgConfig::HTTPLIB)
endforeach()
# --streams measures the weights payloads and the basis body exactly as motexd makes them.
if(TARGET motexd_lib AND TARGET bench_compression)
  target_link_libraries(bench_compression PRIVATE motexd_lib)
endif()
# bench_load's parts (bench/load/: options on CLI11 like the CLI and the daemon, the motexd it
# measures, the epoll client, the run and its report); the motexd process control is
# tests/support/motexd_process.h, shared with the tests' harness (issue 11).
if(TARGET bench_load)
  target_sources(bench_load PRIVATE load/options.cpp load/server.cpp load/epoll_client.cpp load/load_run.cpp)
  target_link_libraries(bench_load PRIVATE CLI11::CLI11)
endif()
# bench_body makes frames bodies with motexd's own writer (server/body_source.h).
if(TARGET motexd_lib AND TARGET bench_body)
  target_link_libraries(bench_body PRIVATE motexd_lib)
endif()
# bench_cursor's baseline is OpenSSL's one-shot HMAC().
if(TARGET bench_cursor)
  find_package(OpenSSL REQUIRED COMPONENTS Crypto)
  target_link_libraries(bench_cursor PRIVATE OpenSSL::Crypto)
endif()
