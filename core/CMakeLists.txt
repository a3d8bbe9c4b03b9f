# The engine, in layers (ARCHITECTURE.md "Modules"). Knows nothing of HTTP.
#   motex_format   the .mtex layout, the Transition record, Draco and grid codecs, content hash
#   motex_runtime  opening a texture and playing it: reader, player, cursor, morphs, morph cache
#   motex_offline  building a texture: kinematics, cost matrix, transition graph, walk check, writer
#   motex_io       animation files: OBJ, PC2, glTF (readers and writers)
#   motex_tools    analysis, plots, procedural demos
# Each layer links only the ones above it: a player (motexd serving, a game client) links
# motex_runtime without the builder; tests/runtime_link_check.cpp keeps it so.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)   # HMAC of cursors (core/runtime/cursor.cpp)

function(motex_layer name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  # The layers also go into libmotex.so (lib/): position-independent code. Calls between the
  # engine's own functions stay direct and inlinable (no interposition: nothing overrides them).
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${name} PRIVATE -fno-semantic-interposition)
  endif()
  if(MOTEX_NATIVE)
    target_compile_options(${name} PRIVATE -march=native)
  endif()
endfunction()

motex_layer(motex_format format)
target_link_libraries(motex_format PUBLIC nlohmann_json::nlohmann_json PRIVATE draco::draco PkgConfig::XXHASH)

motex_layer(motex_runtime runtime)
target_link_libraries(motex_runtime PUBLIC motex_format Threads::Threads PRIVATE OpenSSL::Crypto)

# Frame weights are part of the determinism contract: no build fuses their arithmetic differently.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/runtime/frame_terms.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# Nor the step measures: a source step replayed (a retrace) must measure the same bits as the
# source's own limit, whichever function measured it. -fno-math-errno lets their per-vertex
# sqrt vectorize (it changes no result: the roots are of sums of squares); they are most of a
# build's transition planning.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/runtime/motion_stats.cpp PROPERTIES COMPILE_OPTIONS
  "-ffp-contract=off;-fno-math-errno")

motex_layer(motex_offline offline)
target_link_libraries(motex_offline PUBLIC motex_runtime)

motex_layer(motex_io io)
target_link_libraries(motex_io PUBLIC motex_offline PRIVATE draco::draco glm::glm tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF)

motex_layer(motex_tools tools)
target_link_libraries(motex_tools PUBLIC motex_offline PRIVATE PkgConfig::STB)

# Everything, for the CLI, the daemon and the tests.
add_library(motex_core INTERFACE)
target_link_libraries(motex_core INTERFACE motex_format motex_runtime motex_offline motex_io motex_tools)
