# What `cmake --install` puts where, the CMake package of the kernels and the Debian package of
# the node (packaging/README.md). Components:
#   host  host-sim and the Python module
#   node  the `bracelet` program, its systemd unit and the example configuration (the .deb)
#   dev   the header-only kernels and the CMake package (find_package(bracelet))
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(BRACELET_CMAKE_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/bracelet")

# ---- dev: the kernels as bracelet::kernels
set_target_properties(bracelet_kernels PROPERTIES EXPORT_NAME kernels)
install(TARGETS bracelet_kernels EXPORT braceletTargets COMPONENT dev)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/firmware/kernels/include/bracelet/kernels
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bracelet COMPONENT dev FILES_MATCHING PATTERN "*.hpp")
install(EXPORT braceletTargets NAMESPACE bracelet:: DESTINATION ${BRACELET_CMAKE_INSTALL_DIR}
        COMPONENT dev)
configure_package_config_file(braceletConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/braceletConfig.cmake
                              INSTALL_DESTINATION ${BRACELET_CMAKE_INSTALL_DIR}
                              PATH_VARS CMAKE_INSTALL_INCLUDEDIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/braceletConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion
                                 ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/braceletConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/braceletConfigVersion.cmake
        DESTINATION ${BRACELET_CMAKE_INSTALL_DIR} COMPONENT dev)

# ---- host
if(TARGET host-sim)
  install(TARGETS host-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT host)
endif()

# ---- node: the program is defined at the end of the top-level directory (firmware/linux), so
# its rules and the package are too.
set_property(GLOBAL PROPERTY BRACELET_PACKAGING_DIR ${CMAKE_CURRENT_SOURCE_DIR})
function(bracelet_node_package)
  get_property(dir GLOBAL PROPERTY BRACELET_PACKAGING_DIR)
  include(GNUInstallDirs)  # this runs in the top-level directory's scope
  if(NOT TARGET bracelet)
    message(STATUS "packaging: no `bracelet` program in this build: no node component, no .deb")
    return()
  endif()
  install(TARGETS bracelet RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT node)
  install(FILES ${dir}/bracelet.service DESTINATION lib/systemd/system COMPONENT node)
  # The configuration lives in /etc whatever the prefix (a DESTDIR install moves it too).
  install(FILES ${dir}/bracelet.conf DESTINATION /etc/bracelet COMPONENT node)
  install(FILES ${dir}/README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/bracelet-node
          COMPONENT node)

  # The Debian package: the node component only (make deb; packaging/check_deb.sh).
  set(CPACK_GENERATOR DEB)
  set(CPACK_PACKAGE_NAME bracelet)
  set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
  set(CPACK_PACKAGE_VENDOR "bracelet-node project")
  set(CPACK_PACKAGE_CONTACT "bracelet-node developers <bracelet-node@localhost>")
  set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
      "bracelet arm-tracking node (MPU-9250 + DW1000) for a Linux single-board computer")
  set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
  set(CPACK_COMPONENTS_ALL node)
  set(CPACK_DEB_COMPONENT_INSTALL ON)
  set(CPACK_DEBIAN_NODE_PACKAGE_NAME bracelet-node)
  set(CPACK_DEBIAN_NODE_FILE_NAME DEB-DEFAULT)
  set(CPACK_DEBIAN_NODE_PACKAGE_SECTION misc)
  set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
  string(CONCAT CPACK_DEBIAN_NODE_DESCRIPTION
         "bracelet arm-tracking node for a Linux single-board computer\n"
         "The node loop of the bracelet firmware (MPU-9250 IMU and DW1000 UWB radio over spidev\n"
         "and libgpiod): orientation, UWB ranging and the arm fusion filters, with a systemd unit\n"
         "and an example configuration in /etc/bracelet.")
  if(CMAKE_CROSSCOMPILING)
    # dpkg-shlibdeps cannot read the target's libraries: the dependencies of the program as built.
    if(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
      set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
    endif()
    set(CPACK_DEBIAN_NODE_PACKAGE_DEPENDS "libc6, libstdc++6, libgcc-s1, libgpiod2")
  else()
    set(CPACK_DEBIAN_NODE_PACKAGE_SHLIBDEPS ON)
  endif()
  set(CPACK_DEBIAN_NODE_PACKAGE_CONTROL_EXTRA ${dir}/debian/conffiles)
  set(CPACK_DEBIAN_NODE_PACKAGE_CONTROL_STRICT_PERMISSION ON)
  set(CPACK_OUTPUT_FILE_PREFIX ${CMAKE_BINARY_DIR}/deb)
  include(CPack)
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL bracelet_node_package)
