# install() rules and the CMake package (find_package(EigenpackPlayer) -> Eigenpack::player).
# Everything goes into the "player" component, so `cmake --install BUILD --component player`
# installs the player alone from a build of the whole studio.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(EIGENPACK_PLAYER_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/EigenpackPlayer)
install(TARGETS eigenpack_player EXPORT EigenpackPlayerTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT player
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT player
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT player)
install(DIRECTORY ${CMAKE_CURRENT_LIST_DIR}/../include/eigenpack DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT player)
install(EXPORT EigenpackPlayerTargets NAMESPACE Eigenpack:: DESTINATION ${EIGENPACK_PLAYER_CMAKE_DIR}
        COMPONENT player)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/EigenpackPlayerConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/EigenpackPlayerConfig.cmake
                              INSTALL_DESTINATION ${EIGENPACK_PLAYER_CMAKE_DIR})
# The library's own version (eigenpack_player.h's EIGENPACK_PLAYER_VERSION), not the studio's.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/EigenpackPlayerConfigVersion.cmake VERSION 0.1.0
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/EigenpackPlayerConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/EigenpackPlayerConfigVersion.cmake
        DESTINATION ${EIGENPACK_PLAYER_CMAKE_DIR} COMPONENT player)
