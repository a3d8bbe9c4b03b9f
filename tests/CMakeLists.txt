find_package(Catch2 REQUIRED)
include(Catch)
# One test binary per component file: tests/test_<component>.cpp.
file(GLOB MOTEX_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_library(motex_test_main STATIC test_main.cpp test_support.cpp)
target_link_libraries(motex_test_main PUBLIC Catch2::Catch2 motex_core motex_proto)
target_compile_definitions(motex_test_main PUBLIC
  MOTEX_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  MOTEX_BINARY_DIR="${PROJECT_BINARY_DIR}")
foreach(src ${MOTEX_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE motex_test_main)
  if(TARGET motexd_lib)
    target_link_libraries(${name} PRIVATE motexd_lib)
  endif()
  target_link_libraries(${name} PRIVATE draco::draco PkgConfig::HTTPLIB)
  catch_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES TIMEOUT 600)
endforeach()
