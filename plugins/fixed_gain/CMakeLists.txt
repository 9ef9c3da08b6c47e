# The fixed_gain plugin: an adaptive rule, fixed_gain.constant (K = gain I), the smallest
# example of a rule a plugin adds. Built inside the driftflow tree and installed into its
# plugin folder; the tests are in driftflow's suite (tests/test_rules.cpp).
add_library(fixed_gain MODULE fixed_gain.cpp)
target_link_libraries(fixed_gain PRIVATE driftflow::driftflow)
target_compile_definitions(fixed_gain PRIVATE FIXED_GAIN_VERSION="0.1.0")
target_compile_options(fixed_gain PRIVATE -Wall -Wextra -Wpedantic)
if(TARGET driftflow_warnings)
  target_link_libraries(fixed_gain PRIVATE driftflow_warnings)
endif()
set_target_properties(fixed_gain PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden
                                            VISIBILITY_INLINES_HIDDEN ON
                                            INSTALL_RPATH "$ORIGIN/../.."
                                            LIBRARY_OUTPUT_DIRECTORY "${DRIFTFLOW_PLUGIN_OUTPUT_DIR}")
install(TARGETS fixed_gain LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}/${DRIFTFLOW_PLUGIN_SUBDIR}")
