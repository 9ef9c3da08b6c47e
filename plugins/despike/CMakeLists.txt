# The despike plugin: a causal median-of-window spike remover (stage `despike.median`).
#
# Built two ways from this one file:
#  - inside the driftflow tree (add_subdirectory), against the driftflow target being built,
#    and installed into driftflow's plugin folder;
#  - on its own, the way a third party builds a plugin, against an installed driftflow:
#      cmake -S plugins/despike -B build-despike -DCMAKE_PREFIX_PATH=/where/driftflow/is
#      cmake --build build-despike && ctest --test-dir build-despike
cmake_minimum_required(VERSION 3.25)
project(driftflow_despike VERSION 0.1.0 LANGUAGES CXX)

option(DESPIKE_BUILD_TESTS "Build the plugin's tests (needs doctest)" ON)
# The real recording the pipeline test glitches: the MPU-6050 file shipped with driftflow.
set(DESPIKE_TEST_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../../pipelines/data/mpu6050_static_test.csv"
    CACHE FILEPATH "mpu6050_static_test.csv from driftflow's pipelines/data (for one test)")

if(NOT TARGET driftflow::driftflow)
  find_package(driftflow 0.1 CONFIG REQUIRED)
  set(DESPIKE_IN_TREE OFF)
else()
  set(DESPIKE_IN_TREE ON)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

# A MODULE library: loaded with dlopen, never linked against. Only the entry point is exported.
if(DESPIKE_IN_TREE)
  add_library(despike MODULE despike_stage.cpp median_despike.cpp)
  target_link_libraries(despike PRIVATE driftflow::driftflow)
  set_target_properties(despike PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden
                                           VISIBILITY_INLINES_HIDDEN ON
                                           INSTALL_RPATH "$ORIGIN/../..")
else()
  # What the installed package offers a plugin: MODULE, driftflow::driftflow, hidden symbols.
  driftflow_add_plugin(despike despike_stage.cpp median_despike.cpp)
endif()
target_compile_definitions(despike PRIVATE DESPIKE_VERSION="${PROJECT_VERSION}")
target_compile_options(despike PRIVATE -Wall -Wextra -Wpedantic)

if(TARGET driftflow_warnings)
  target_link_libraries(despike PRIVATE driftflow_warnings)  # -Werror in driftflow's CI
endif()

if(DESPIKE_IN_TREE)
  # Beside the library in the build tree, as in an install, so driftflow finds it there too.
  set_target_properties(despike PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${DRIFTFLOW_PLUGIN_OUTPUT_DIR}")
  install(TARGETS despike LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}/${DRIFTFLOW_PLUGIN_SUBDIR}")
else()
  # Into the driftflow install's plugin folder by default, where `plugins: [libdespike.so]`
  # finds it; any folder in DRIFTFLOW_PLUGIN_PATH works as well.
  set(DESPIKE_INSTALL_DIR "${DRIFTFLOW_PLUGIN_DIR}" CACHE PATH "where to install libdespike.so")
  install(TARGETS despike LIBRARY DESTINATION "${DESPIKE_INSTALL_DIR}")
endif()

if(DESPIKE_BUILD_TESTS AND (NOT DESPIKE_IN_TREE OR DRIFTFLOW_BUILD_TESTS))
  find_package(doctest 2.4 QUIET)
  if(NOT doctest_FOUND)
    message(WARNING "doctest not found: the plugin's tests are not built "
                    "(apt-get install doctest-dev, or -DDESPIKE_BUILD_TESTS=OFF)")
    return()
  endif()
  if(NOT DESPIKE_IN_TREE)
    enable_testing()
  endif()
  # The maths is tested directly (the class is compiled in), the plugin through a pipeline.
  add_executable(despike_tests tests/test_despike.cpp median_despike.cpp)
  target_include_directories(despike_tests PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(despike_tests PRIVATE driftflow::driftflow doctest::doctest)
  target_compile_options(despike_tests PRIVATE -Wall -Wextra -Wpedantic)
  target_compile_definitions(despike_tests PRIVATE
    DESPIKE_PLUGIN_FILE="$<TARGET_FILE:despike>"
    DESPIKE_TEST_DATA="${DESPIKE_TEST_DATA}")
  add_dependencies(despike_tests despike)
  include(doctest)
  doctest_discover_tests(despike_tests PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")
endif()
