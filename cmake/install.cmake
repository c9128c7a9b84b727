# `cmake --install` puts the library, its public headers, the command and a
# CMake package in place: find_package(clrender) gives clrender::clrender.
# Kernels are embedded in the library, so nothing else is needed at run time.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(CLRENDER_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/clrender)
install(TARGETS clrender EXPORT clrenderTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS clrender_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/clrender
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT clrenderTargets NAMESPACE clrender:: DESTINATION ${CLRENDER_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/clrenderConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/clrenderConfig.cmake
                              INSTALL_DESTINATION ${CLRENDER_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/clrenderConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/clrenderConfig.cmake
              ${PROJECT_BINARY_DIR}/clrenderConfigVersion.cmake
        DESTINATION ${CLRENDER_CMAKE_DIR})
