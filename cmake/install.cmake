# What `cmake --install` puts in place: the headers, the library, the tool, the built-in plugins,
# a CMake package (find_package(driftflow CONFIG) -> driftflow::driftflow) and driftflow.pc.
include(CMakePackageConfigHelpers)

set(DRIFTFLOW_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/driftflow")

install(TARGETS driftflow EXPORT driftflowTargets
        LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
install(DIRECTORY include/driftflow DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}"
        FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
install(FILES "${PROJECT_BINARY_DIR}/include/driftflow/version.hpp"
              "${PROJECT_BINARY_DIR}/include/driftflow/version.h"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/driftflow")
install(TARGETS driftflow_cli RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")

install(EXPORT driftflowTargets NAMESPACE driftflow:: DESTINATION "${DRIFTFLOW_CMAKE_DIR}")
set(DRIFTFLOW_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/${DRIFTFLOW_PLUGIN_SUBDIR}")
configure_package_config_file(cmake/driftflowConfig.cmake.in
  "${PROJECT_BINARY_DIR}/driftflowConfig.cmake" INSTALL_DESTINATION "${DRIFTFLOW_CMAKE_DIR}"
  PATH_VARS DRIFTFLOW_PLUGIN_INSTALL_DIR)
write_basic_package_version_file("${PROJECT_BINARY_DIR}/driftflowConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/driftflowConfig.cmake"
              "${PROJECT_BINARY_DIR}/driftflowConfigVersion.cmake"
        DESTINATION "${DRIFTFLOW_CMAKE_DIR}")

# pkg-config: the C API and the C++ headers need only Eigen's include path besides ours.
# The prefix is found from the .pc file's own place, so the package can be installed anywhere
# (cmake --install --prefix) and still be found.
file(RELATIVE_PATH DRIFTFLOW_PC_TO_PREFIX "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
configure_file(cmake/driftflow.pc.in "${PROJECT_BINARY_DIR}/driftflow.pc" @ONLY)
install(FILES "${PROJECT_BINARY_DIR}/driftflow.pc"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
