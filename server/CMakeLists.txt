# motexd: the daemon. server_lib holds everything but main() so tests can link it.
file(GLOB MOTEXD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER MOTEXD_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
if(MOTEXD_SOURCES)
  add_library(motexd_lib STATIC ${MOTEXD_SOURCES})
  target_include_directories(motexd_lib PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(motexd_lib PUBLIC motex_core motex_proto PkgConfig::HTTPLIB CLI11::CLI11 PRIVATE PkgConfig::XXHASH)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(motexd main.cpp)
  target_link_libraries(motexd PRIVATE motexd_lib)
endif()

# motexd_build_info: the version and the commit at configure time, on one small file only (a
# new commit recompiles it alone).
set(MOTEX_COMMIT "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE motex_git_commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE motex_git_rc)
  if(motex_git_rc EQUAL 0 AND motex_git_commit MATCHES "^[0-9a-f]+$")
    set(MOTEX_COMMIT "${motex_git_commit}")
  endif()
endif()
if(TARGET motexd_lib)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/process_metrics.cpp PROPERTIES COMPILE_DEFINITIONS
    "MOTEX_VERSION=\"${PROJECT_VERSION}\";MOTEX_COMMIT=\"${MOTEX_COMMIT}\"")
endif()
