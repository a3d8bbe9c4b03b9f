# motex_core: the engine. Knows nothing of HTTP.
file(GLOB MOTEX_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)   # HMAC of cursors (core/cursor.cpp)
add_library(motex_core STATIC ${MOTEX_CORE_SOURCES})
target_include_directories(motex_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(motex_core
  PUBLIC nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE draco::draco glm::glm tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF PkgConfig::XXHASH PkgConfig::STB OpenSSL::Crypto)
# Frame weights are part of the determinism contract: no build fuses their arithmetic differently.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/frame_terms.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
if(MOTEX_NATIVE)
  target_compile_options(motex_core PRIVATE -march=native)
endif()
