# A consumer of the installed motex package:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/motex/is/installed && cmake --build build
# -DPLAY_TO_PC2_STATIC=ON links the static libmotex.a instead of libmotex.so.
cmake_minimum_required(VERSION 3.16)
project(play_to_pc2 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)   # the public headers need C++17, not the engine's C++20
set(CMAKE_CXX_STANDARD_REQUIRED ON)

option(PLAY_TO_PC2_STATIC "Link the static libmotex" OFF)
add_executable(play_to_pc2 main.cpp)
if(PLAY_TO_PC2_STATIC)
  find_package(motex 0.1 REQUIRED COMPONENTS static)
  target_link_libraries(play_to_pc2 PRIVATE motex::motex_static)
else()
  find_package(motex 0.1 REQUIRED)
  target_link_libraries(play_to_pc2 PRIVATE motex::motex)
endif()
