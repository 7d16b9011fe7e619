# Installation (cmake --install BUILD --prefix P) and the Debian package (make package):
#   P/include/poise/…                         the public headers
#   P/lib/libpoise_*.a                        the layers (static)
#   P/lib/cmake/poise/poiseConfig.cmake       find_package(poise CONFIG) → poise::poise
#   P/lib/pkgconfig/poise.pc                  pkg-config --cflags --libs poise
#   P/bin/poise                               the command-line tool
#   P/lib/python3/dist-packages/poise/        the Python package (python/CMakeLists.txt)
include(CMakePackageConfigHelpers)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/poise DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(POISE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/poise)
install(EXPORT poiseTargets NAMESPACE poise:: DESTINATION ${POISE_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/poiseConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/poiseConfig.cmake
                              INSTALL_DESTINATION ${POISE_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/poiseConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/poiseConfig.cmake ${PROJECT_BINARY_DIR}/poiseConfigVersion.cmake
        DESTINATION ${POISE_CMAKE_DIR})

# pkg-config: the layers in link order, then the libraries they use.
set(POISE_PC_LIBS "-lpoise_io -lpoise_report_assets -lpoise_pipeline -lpoise_control -lpoise_validate -lpoise_observer -lpoise_lab -lpoise_ident -lpoise_stage -lpoise_linalg -lpoise_core")
set(POISE_PC_CFLAGS "")
if(POISE_NATIVE)
  set(POISE_PC_CFLAGS "-march=native")  # the instruction set poise was built for (Eigen's ABI)
endif()
configure_file(${PROJECT_SOURCE_DIR}/cmake/poise.pc.in ${PROJECT_BINARY_DIR}/poise.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/poise.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# make package: a Debian package of all of it (CPack's DEB generator).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME poise)
set(CPACK_PACKAGE_VENDOR "poise")
set(CPACK_PACKAGE_CONTACT "poise developers <poise@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_DEPENDS
    "libopenblas0 | liblapack3, libmatio11, zlib1g, libtomlplusplus3, python3, python3-numpy, libeigen3-dev, libmatio-dev, nlohmann-json3-dev, libtomlplusplus-dev, libboost-dev, liblapack-dev, zlib1g-dev")
include(CPack)
