# libmotex: the public API (include/motex/) over the engine, as a shared library whose only
# exported symbols are that API, and as one self-contained static archive.
#   libmotex         libmotex.so.<major.minor> (SONAME), the engine linked in and hidden
#   libmotex_static  libmotex.a: the API and the engine's format/runtime/offline/tools objects
# Both are exported as motex::motex and motex::motex_static (cmake/motex_install.cmake).

# The API's header version.h carries the project version.
configure_file(${PROJECT_SOURCE_DIR}/include/motex/version.h.in ${PROJECT_BINARY_DIR}/include/motex/version.h @ONLY)

# The facade, compiled once for both libraries: hidden by default, MOTEX_API exports.
file(GLOB MOTEX_API_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(motex_api_objects OBJECT ${MOTEX_API_SOURCES})
target_link_libraries(motex_api_objects PRIVATE motex_runtime motex_tools)
target_include_directories(motex_api_objects PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
set_target_properties(motex_api_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

# 0.x: every minor version may change the ABI, so the SONAME carries major.minor.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(MOTEX_SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
else()
  set(MOTEX_SOVERSION ${PROJECT_VERSION_MAJOR})
endif()
set(MOTEX_SOVERSION ${MOTEX_SOVERSION} PARENT_SCOPE)

set(public_includes
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

add_library(libmotex SHARED $<TARGET_OBJECTS:motex_api_objects>)
target_include_directories(libmotex PUBLIC ${public_includes})
# --exclude-libs: the static engine's symbols stay local to the .so (not in its ABI, and no
# clash with a program that links its own copy of the engine).
target_link_libraries(libmotex PRIVATE motex_runtime motex_tools)
target_link_options(libmotex PRIVATE -Wl,--exclude-libs,ALL)
if(NOT MOTEX_SANITIZE)
  # Every symbol resolved at link time (sanitizer runtimes live in the executable instead).
  target_link_options(libmotex PRIVATE -Wl,--no-undefined)
endif()
set_target_properties(libmotex PROPERTIES OUTPUT_NAME motex EXPORT_NAME motex
  VERSION ${PROJECT_VERSION} SOVERSION ${MOTEX_SOVERSION})

find_package(OpenSSL REQUIRED COMPONENTS Crypto)   # imported targets are per folder (core/ has its own)
# One archive a consumer links alone (plus the system libraries below): the engine's layers
# are separate archives in the build, so their objects are added here.
add_library(libmotex_static STATIC $<TARGET_OBJECTS:motex_api_objects>
  $<TARGET_OBJECTS:motex_format> $<TARGET_OBJECTS:motex_runtime> $<TARGET_OBJECTS:motex_offline>
  $<TARGET_OBJECTS:motex_tools>)
target_include_directories(libmotex_static PUBLIC ${public_includes})
target_link_libraries(libmotex_static INTERFACE
  $<LINK_ONLY:draco::draco> $<LINK_ONLY:OpenSSL::Crypto> $<LINK_ONLY:Threads::Threads> $<LINK_ONLY:xxhash>)
set_target_properties(libmotex_static PROPERTIES OUTPUT_NAME motex EXPORT_NAME motex_static)
