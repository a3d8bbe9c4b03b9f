file(GLOB MOTEX_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(motex ${MOTEX_CLI_SOURCES})
target_link_libraries(motex PRIVATE motex_core motex_proto CLI11::CLI11 PkgConfig::HTTPLIB)
target_compile_definitions(motex PRIVATE MOTEX_VERSION="${PROJECT_VERSION}")
