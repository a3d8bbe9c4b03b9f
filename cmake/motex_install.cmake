# `cmake --install`: the programs, libmotex (shared + static), its headers, the CMake package
# (motexConfig.cmake: motex::motex, motex::motex_static) and motex.pc. Relocatable: the package
# files find the prefix from where they are, so `--prefix` at install time works.
include(CMakePackageConfigHelpers)

install(TARGETS motex RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET motexd)
  install(TARGETS motexd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

install(TARGETS libmotex libmotex_static EXPORT motexTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT Development
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/motex DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h")
install(FILES ${PROJECT_BINARY_DIR}/include/motex/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/motex)

set(MOTEX_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/motex)
install(EXPORT motexTargets NAMESPACE motex:: DESTINATION ${MOTEX_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/motexConfig.cmake.in
  ${PROJECT_BINARY_DIR}/motexConfig.cmake INSTALL_DESTINATION ${MOTEX_CMAKE_DIR})
# Same minor version while 0.x, as the SONAME (lib/CMakeLists.txt).
write_basic_package_version_file(${PROJECT_BINARY_DIR}/motexConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/motexConfig.cmake ${PROJECT_BINARY_DIR}/motexConfigVersion.cmake
  DESTINATION ${MOTEX_CMAKE_DIR})

# motex.pc: prefix relative to the .pc file's own folder (pkg-config's ${pcfiledir}).
file(RELATIVE_PATH MOTEX_PC_TO_PREFIX /root/${CMAKE_INSTALL_LIBDIR}/pkgconfig /root)
configure_file(${PROJECT_SOURCE_DIR}/cmake/motex.pc.in ${PROJECT_BINARY_DIR}/motex.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/motex.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
